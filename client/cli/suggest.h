#pragma once
// Command-line help for people: "did you mean" for mistyped subcommands and options, and
// per-command flags given before the subcommand (`anacal-cli --local fit profile ...`).
#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

namespace anacal::cli {

// Optimal string alignment distance (Levenshtein with adjacent transpositions: "fhwm" -> "fwhm" is 1).
int edit_distance(const std::string& a, const std::string& b);

// The closest of `candidates` to `word` within a distance that scales with its length (1 for
// short words, 2 from 5 characters, 3 from 12), or none.
std::optional<std::string> closest(const std::string& word, const std::vector<std::string>& candidates);

// After a failed parse: "unknown command 'mesure'; did you mean 'measure'?" or "unknown option
// '--psf-fhwm' for 'anacal-cli measure'; did you mean '--psf-fwhm'?" for the first unknown
// subcommand or long option in `args` (argv without the program name), or none.
std::optional<std::string> suggestion(CLI::App& app, const std::vector<std::string>& args);

// Moves the flags in `movable` (e.g. "--local") that appear before the subcommand that defines
// them to the end of the options (before a `--`), so that they reach that subcommand; a flag
// the command path already accepts where it stands is left alone.
std::vector<std::string> move_command_flags(CLI::App& app, std::vector<std::string> args,
                                            const std::vector<std::string>& movable);

}  // namespace anacal::cli
