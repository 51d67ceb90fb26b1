#include "suggest.h"

#include <algorithm>
#include <functional>

namespace anacal::cli {
namespace {

std::vector<CLI::App*> subcommands_of(CLI::App& app) {
  return app.get_subcommands([](CLI::App*) { return true; });
}

CLI::App* find_subcommand(CLI::App& app, const std::string& name) {
  for (CLI::App* sub : subcommands_of(app)) {
    if (sub->get_name() == name) return sub;
    const auto& aliases = sub->get_aliases();
    if (std::find(aliases.begin(), aliases.end(), name) != aliases.end()) return sub;
  }
  return nullptr;
}

// Options of `app` and of its parents (fallthrough makes them valid after the subcommand).
CLI::Option* find_option(CLI::App* app, const std::string& name) {
  for (; app; app = app->get_parent())
    if (CLI::Option* o = app->get_option_no_throw(name)) return o;
  return nullptr;
}

std::vector<std::string> long_names(CLI::App* app) {
  std::vector<std::string> out;
  for (; app; app = app->get_parent())
    for (const CLI::Option* o : app->get_options())
      for (const std::string& n : o->get_lnames()) out.push_back("--" + n);
  return out;
}

std::string command_path(CLI::App* app) {
  std::string path;
  for (; app; app = app->get_parent()) path = app->get_parent() ? " " + app->get_name() + path : "anacal-cli" + path;
  return path;
}

// Walks the arguments as the parser does, calling `on_token(index, app)` for every argument with
// the (sub)command it belongs to; stops when `on_token` returns false.
void walk(CLI::App& top, const std::vector<std::string>& args,
          const std::function<bool(std::size_t, CLI::App*, bool is_value)>& on_token) {
  CLI::App* app = &top;
  bool in_values = false;  // after a multi-valued option: bare words are its values
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--") return;
    if (a.size() > 1 && a[0] == '-') {
      in_values = false;
      if (!on_token(i, app, false)) return;
      if (a.rfind("--", 0) != 0 || a.find('=') != std::string::npos) continue;
      const CLI::Option* o = find_option(app, a);
      if (!o || o->get_type_size_max() == 0) continue;  // unknown, or a flag
      if (o->get_expected_max() > 1 || o->get_items_expected_max() > 1)
        in_values = true;
      else
        ++i;  // its one value
      continue;
    }
    if (in_values) {
      if (!on_token(i, app, true)) return;
      continue;
    }
    if (CLI::App* sub = find_subcommand(*app, a)) {
      app = sub;
      continue;
    }
    if (!on_token(i, app, false)) return;
  }
}

}  // namespace

int edit_distance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1, 0));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = static_cast<int>(i);
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      const int cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}

std::optional<std::string> closest(const std::string& word, const std::vector<std::string>& candidates) {
  const std::size_t core = word.rfind("--", 0) == 0 ? word.size() - 2 : word.size();
  const int limit = core >= 12 ? 3 : core >= 5 ? 2 : 1;
  std::optional<std::string> best;
  int best_d = limit + 1;
  for (const std::string& c : candidates) {
    const int d = edit_distance(word, c);
    if (d < best_d) best_d = d, best = c;
  }
  return best;
}

std::optional<std::string> suggestion(CLI::App& app, const std::vector<std::string>& args) {
  std::optional<std::string> out;
  walk(app, args, [&](std::size_t i, CLI::App* at, bool is_value) {
    if (is_value) return true;
    const std::string& a = args[i];
    if (a.rfind("--", 0) == 0) {
      const std::string name = a.substr(0, a.find('='));
      if (find_option(at, name)) return true;
      out = "unknown option '" + name + "' for '" + command_path(at) + "'";
      if (auto c = closest(name, long_names(at))) *out += "; did you mean '" + *c + "'?";
      return false;
    }
    if (a[0] == '-') return true;  // short options: CLI11's own message is clear enough
    const auto subs = subcommands_of(*at);
    if (subs.empty()) return true;  // a positional argument of a leaf command
    std::vector<std::string> names;
    for (CLI::App* s : subs) names.push_back(s->get_name());
    out = "unknown command '" + a + "' for '" + command_path(at) + "'";
    if (auto c = closest(a, names)) *out += "; did you mean '" + *c + "'?";
    else {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      *out += " (commands: " + list + ")";
    }
    return false;
  });
  return out;
}

std::vector<std::string> move_command_flags(CLI::App& app, std::vector<std::string> args,
                                            const std::vector<std::string>& movable) {
  std::vector<std::size_t> moved;
  walk(app, args, [&](std::size_t i, CLI::App* at, bool is_value) {
    if (!is_value && std::find(movable.begin(), movable.end(), args[i]) != movable.end() && !find_option(at, args[i]))
      moved.push_back(i);
    return true;
  });
  if (moved.empty()) return args;
  std::vector<std::string> rest, flags;
  for (std::size_t i = 0; i < args.size(); ++i)
    (std::find(moved.begin(), moved.end(), i) != moved.end() ? flags : rest).push_back(args[i]);
  auto end = std::find(rest.begin(), rest.end(), "--");
  rest.insert(end, flags.begin(), flags.end());
  return rest;
}

}  // namespace anacal::cli
