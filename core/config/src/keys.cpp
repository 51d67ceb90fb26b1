#include "keys.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "anacal/config/numbers.h"
#include "anacal/core/error.h"

namespace anacal::config::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A range of finite numbers with open or closed ends.
struct Interval {
  double lo = -kInf;
  double hi = kInf;
  bool lo_closed = false;
  bool hi_closed = false;

  bool contains(double x) const {
    if (!number_problem(x, NumberRule::kFinite).empty()) return false;  // the shared rule: finite, not subnormal
    if (x < lo || (x == lo && !lo_closed)) return false;
    if (x > hi || (x == hi && !hi_closed)) return false;
    return true;
  }
  std::string text() const {
    if (lo == -kInf && hi == kInf) return "a finite number";
    if (hi == kInf) return (lo_closed ? ">= " : "> ") + format_double(lo);
    if (lo == -kInf) return (hi_closed ? "<= " : "< ") + format_double(hi);
    return std::string("in ") + (lo_closed ? "[" : "(") + format_double(lo) + ", " + format_double(hi) +
           (hi_closed ? "]" : ")");
  }
};

Interval positive() { return {0.0, kInf, false, false}; }
Interval non_negative() { return {0.0, kInf, true, false}; }
Interval any_finite() { return {}; }

// `access` is a generic lambda returning a reference to the field, for const and mutable Settings.
template <class Access>
KeySpec number_key(std::string key, Access access, Interval range, std::vector<std::string> comment) {
  KeySpec spec;
  spec.key = std::move(key);
  spec.comment = std::move(comment);
  spec.allowed = range.text();
  spec.set = [access](Settings& s, const ScalarValue& v) { access(s) = parse_number(v); };
  spec.yaml_value = [access](const Settings& s) { return format_double(access(s)); };
  spec.valid = [access, range](const Settings& s) { return range.contains(access(s)); };
  return spec;
}

template <class Access>
KeySpec optional_number_key(std::string key, Access access, Interval range, std::vector<std::string> comment) {
  KeySpec spec;
  spec.key = std::move(key);
  spec.comment = std::move(comment);
  spec.allowed = range.text() + ", or null / none";
  spec.set = [access](Settings& s, const ScalarValue& v) { access(s) = parse_optional_number(v); };
  spec.yaml_value = [access](const Settings& s) {
    const std::optional<double>& x = access(s);
    return x ? format_double(*x) : std::string("null");
  };
  spec.valid = [access, range](const Settings& s) {
    const std::optional<double>& x = access(s);
    return !x || range.contains(*x);
  };
  return spec;
}

template <class Access>
KeySpec integer_key(std::string key, Access access, long long lo, long long hi, bool even,
                    std::vector<std::string> comment) {
  KeySpec spec;
  spec.key = std::move(key);
  spec.comment = std::move(comment);
  spec.allowed = std::string(even ? "an even " : "an ") + "integer " +
                 (hi == std::numeric_limits<int>::max() ? ">= " + std::to_string(lo)
                                                        : "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  spec.set = [access, allowed = spec.allowed](Settings& s, const ScalarValue& v) {
    long long x = parse_integer(v);
    if (x < std::numeric_limits<int>::min() || x > std::numeric_limits<int>::max())
      throw ValueError("must be " + allowed + ", got " + v.text);
    access(s) = static_cast<int>(x);
  };
  spec.yaml_value = [access](const Settings& s) { return std::to_string(access(s)); };
  spec.valid = [access, lo, hi, even](const Settings& s) {
    int x = access(s);
    return x >= lo && x <= hi && (!even || x % 2 == 0);
  };
  return spec;
}

std::string join(const std::vector<std::string>& items, std::string_view sep) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : std::string(sep)) + item;
  return out;
}

std::string choice_yaml(const std::string& text) { return is_plain_word(text) ? text : double_quoted(text); }

template <class Access>
KeySpec choice_key(std::string key, Access access, std::vector<std::string> choices, std::vector<std::string> comment) {
  KeySpec spec;
  spec.key = std::move(key);
  spec.comment = std::move(comment);
  spec.allowed = "one of " + join(choices, ", ");
  spec.set = [access, choices](Settings& s, const ScalarValue& v) { access(s) = parse_choice(v, choices); };
  spec.yaml_value = [access](const Settings& s) { return choice_yaml(access(s)); };
  spec.valid = [access, choices](const Settings& s) {
    return std::find(choices.begin(), choices.end(), access(s)) != choices.end();
  };
  return spec;
}

template <class Access>
KeySpec text_key(std::string key, Access access, std::vector<std::string> comment) {
  KeySpec spec;
  spec.key = std::move(key);
  spec.comment = std::move(comment);
  spec.allowed = "any text";
  spec.set = [access](Settings& s, const ScalarValue& v) { access(s) = parse_text(v); };
  spec.yaml_value = [access](const Settings& s) { return double_quoted(access(s)); };
  spec.valid = [](const Settings&) { return true; };
  return spec;
}

const char* units_name(ThresholdUnits u) { return u == ThresholdUnits::kSigma ? "sigma" : "absolute"; }

KeySpec threshold_units_key() {
  KeySpec spec;
  spec.key = "fpfs.threshold_units";
  spec.comment = {
      "Units of c0, omega_r2, v_min and omega_v. absolute: flux units referenced to zero point 30,",
      "multiplied by zero_point_ratio = 10^((mag_zero - 30)/2.5) (AnaCal 0.7.1; r2_min is scaled too).",
      "sigma: multiples of the measured mode noise (c0, omega_r2 in sigma0; v_min, omega_v in sigma_v).",
  };
  spec.allowed = "one of absolute, sigma";
  spec.set = [](Settings& s, const ScalarValue& v) {
    s.fpfs.threshold_units =
        parse_choice(v, {"absolute", "sigma"}) == "sigma" ? ThresholdUnits::kSigma : ThresholdUnits::kAbsolute;
  };
  spec.yaml_value = [](const Settings& s) { return std::string(units_name(s.fpfs.threshold_units)); };
  spec.valid = [](const Settings& s) {
    return s.fpfs.threshold_units == ThresholdUnits::kAbsolute || s.fpfs.threshold_units == ThresholdUnits::kSigma;
  };
  return spec;
}

std::vector<KeySpec> make_specs() {
  std::vector<KeySpec> specs;
  specs.push_back(choice_key(
      "preset", [](auto& s) -> auto& { return s.fpfs.preset; }, preset_names(),
      {"Estimator preset, applied before every other key (it resets all fpfs.* keys).",
       "anacal071: AnaCal 0.7.1 FpfsConfig defaults, absolute thresholds at zero point 30.",
       "paper_table1: Li et al. 2024 Table 1, thresholds in units of the measured noise sigma."}));

  specs.push_back(integer_key(
      "fpfs.npix", [](auto& s) -> auto& { return s.fpfs.npix; }, 16, 512, true,
      {"Stamp size N in pixels: each source is measured on an N x N stamp (one FFT per source),",
       "and the PSF is placed on the same N x N grid. Need not be a power of two."}));
  specs.push_back(number_key(
      "fpfs.kmax_thres", [](auto& s) -> auto& { return s.fpfs.kmax_thres; }, Interval{0.0, 1.0, false, false},
      {"Fourier cut-off: k_lim is the smallest |k| where exp(-k^2 sigma_h^2)/|P(k)|^2 < kmax_thres",
       "(Gaussian kernel over PSF power); modes beyond k_lim are set to zero."}));
  specs.push_back(integer_key(
      "fpfs.bound", [](auto& s) -> auto& { return s.fpfs.bound; }, 0, std::numeric_limits<int>::max(), false,
      {"Minimum distance in pixels of a detection from every image edge."}));

  KeySpec sigma = number_key(
      "fpfs.sigma_shapelets", [](auto& s) -> auto& { return s.fpfs.sigma_shapelets; }, positive(),
      {"Scale sigma_h in arcsec of the Gaussian shapelet kernel, also the detection smoothing scale."});
  sigma.allowed += ", and < npix * pixel_scale / 4 when the pixel scale is set";
  sigma.related_key = "observation.pixel_scale";
  sigma.valid = [](const Settings& s) {
    double v = s.fpfs.sigma_shapelets;
    if (!std::isfinite(v) || v <= 0) return false;
    const auto& scale = s.observation.pixel_scale;
    return !scale || v < s.fpfs.npix * *scale / 4.0;
  };
  specs.push_back(std::move(sigma));
  specs.push_back(number_key(
      "fpfs.sigma_shapelets1", [](auto& s) -> auto& { return s.fpfs.sigma_shapelets1; }, any_finite(),
      {"Kernel scale in arcsec of an extra set of shapelet modes (extra catalogue columns); <= 0: off."}));
  specs.push_back(number_key(
      "fpfs.sigma_shapelets2", [](auto& s) -> auto& { return s.fpfs.sigma_shapelets2; }, any_finite(),
      {"Kernel scale in arcsec of a second extra set of shapelet modes; <= 0: off."}));
  specs.push_back(number_key(
      "fpfs.pthres", [](auto& s) -> auto& { return s.fpfs.pthres; }, Interval{0.06, 1.0, true, false},
      {"Detection weight threshold w_min: w_det = zeta(p; pthres, 0.04), p = product of the four",
       "neighbour smoothsteps; a candidate pixel needs p > pthres - 0.06, hence pthres >= 0.06."}));
  specs.push_back(number_key(
      "fpfs.fthres", [](auto& s) -> auto& { return s.fpfs.fthres; }, positive(),
      {"Detection threshold on the smoothed pixel value: S > fthres * sigma0 * pixel_scale^2."}));
  specs.push_back(number_key(
      "fpfs.omega_r2", [](auto& s) -> auto& { return s.fpfs.omega_r2; }, positive(),
      {"Omega_2, centre and half-width of the size cut",
       "w2 = zeta(r2; Omega_2, Omega_2) with r2 = M20 + (1 - r2_min) M00.",
       "absolute: flux units at zero point 30, times zero_point_ratio; sigma: times sigma0."}));
  specs.push_back(number_key(
      "fpfs.r2_min", [](auto& s) -> auto& { return s.fpfs.r2_min; }, Interval{0.0, 1.0, true, true},
      {"r_min of the size cut r2 = M20 + (1 - r2_min) M00. Dimensionless, but with absolute units",
       "AnaCal 0.7.1 multiplies it by zero_point_ratio as well (reproduced for agreement)."}));
  specs.push_back(number_key(
      "fpfs.omega_v", [](auto& s) -> auto& { return s.fpfs.omega_v; }, positive(),
      {"Omega_v, half-width of the neighbour smoothstep zeta(v_i; v_min, omega_v) (peak test, w_det).",
       "absolute: flux units at zero point 30, times zero_point_ratio; sigma: times sigma_v."}));
  specs.push_back(number_key(
      "fpfs.v_min", [](auto& s) -> auto& { return s.fpfs.v_min; }, non_negative(),
      {"mu_v, centre of the neighbour smoothstep; v_i = smoothed value at the source minus the value",
       "at one of its four neighbours.",
       "absolute: flux units at zero point 30, times zero_point_ratio; sigma: times sigma_v."}));
  specs.push_back(number_key(
      "fpfs.snr_min", [](auto& s) -> auto& { return s.fpfs.snr_min; }, non_negative(),
      {"S/N cut s_min on M00: w0l = zeta(M00; snr_min * sigma0, 1.6 sigma0). Always in units of sigma0."}));
  specs.push_back(number_key(
      "fpfs.c0", [](auto& s) -> auto& { return s.fpfs.c0; }, positive(),
      {"C, the regulariser in e = M22 / (M00 + C).",
       "absolute: flux units at zero point 30, times zero_point_ratio; sigma: times sigma0."}));
  specs.push_back(optional_number_key(
      "fpfs.m00_max", [](auto& s) -> auto& { return s.fpfs.m00_max; }, positive(),
      {"Upper flux cut w0u = zeta(-M00; -m00_max, 1.6 sigma0), i.e. M00 < m00_max. Hard-coded to 500",
       "in AnaCal and never rescaled by mag_zero (drops galaxies brighter than ~mag 22.4 at zero",
       "point 30). null or none switches the cut off."}));
  specs.push_back(threshold_units_key());

  specs.push_back(optional_number_key(
      "observation.pixel_scale", [](auto& s) -> auto& { return s.observation.pixel_scale; },
      Interval{0.0, 10.0, false, false},
      {"Pixel scale in arcsec/pixel; null = from the image header: its celestial WCS (the Jacobian at",
       "the image centre), else PIXSCALE. Given with a WCS, it must agree with it to 1e-3."}));
  specs.push_back(number_key(
      "observation.mag_zero", [](auto& s) -> auto& { return s.observation.mag_zero; },
      Interval{0.0, 50.0, false, false},
      {"Photometric zero point. Only rescales the absolute thresholds by zero_point_ratio =",
       "10^((mag_zero - 30)/2.5); 30 means flux = 10^(0.4 (30 - mag))."}));
  specs.push_back(optional_number_key(
      "observation.noise_variance", [](auto& s) -> auto& { return s.observation.noise_variance; }, positive(),
      {"Per-pixel noise variance V (image units squared); sets sigma0 and sigma_v (computed with 2V).",
       "null = from the image header, else estimated from the image."}));
  specs.push_back(choice_key(
      "observation.psf.model", [](auto& s) -> auto& { return s.observation.psf.model; },
      {"moffat", "gaussian", "image"},
      {"PSF model: moffat (fwhm, beta), gaussian (fwhm) or image (psf.file)."}));
  specs.push_back(number_key(
      "observation.psf.fwhm", [](auto& s) -> auto& { return s.observation.psf.fwhm; }, positive(),
      {"PSF FWHM in arcsec (moffat and gaussian)."}));
  KeySpec beta = number_key(
      "observation.psf.beta", [](auto& s) -> auto& { return s.observation.psf.beta; }, any_finite(),
      {"Moffat index beta (untruncated profile)."});
  beta.allowed = "> 1 when psf.model = moffat (finite flux), else a finite number";
  beta.related_key = "observation.psf.model";
  beta.valid = [](const Settings& s) {
    double b = s.observation.psf.beta;
    return std::isfinite(b) && (s.observation.psf.model != "moffat" || b > 1.0);
  };
  specs.push_back(std::move(beta));
  KeySpec file = text_key(
      "observation.psf.file", [](auto& s) -> auto& { return s.observation.psf.file; },
      {"FITS file with the PSF image (psf.model = image), pixel response included; it is normalised",
       "and re-centred on pixel N/2 of the N x N grid."});
  file.allowed = "a file name, required when psf.model = image";
  file.related_key = "observation.psf.model";
  file.valid = [](const Settings& s) { return s.observation.psf.model != "image" || !s.observation.psf.file.empty(); };
  specs.push_back(std::move(file));
  specs.push_back(text_key(
      "observation.psf.hdu", [](auto& s) -> auto& { return s.observation.psf.hdu; },
      {"HDU of psf.file: index or EXTNAME; empty = the first HDU with a 2-D image."}));
  return specs;
}

const std::vector<std::string>& sections() {
  static const std::vector<std::string> kSections = {"fpfs", "observation", "observation.psf"};
  return kSections;
}

std::string_view last_component(std::string_view key) {
  auto dot = key.rfind('.');
  return dot == std::string_view::npos ? key : key.substr(dot + 1);
}

// Optimal string alignment distance (Levenshtein plus adjacent transpositions).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

}  // namespace

const std::vector<KeySpec>& key_specs() {
  static const std::vector<KeySpec> kSpecs = make_specs();
  return kSpecs;
}

const KeySpec* find_key(std::string_view canonical) {
  for (const auto& spec : key_specs())
    if (spec.key == canonical) return &spec;
  return nullptr;
}

bool is_section(std::string_view dotted) {
  const auto& s = sections();
  return std::find(s.begin(), s.end(), dotted) != s.end();
}

std::string section_members(std::string_view section) {
  std::vector<std::string> names;
  auto add = [&](std::string_view full) {
    std::string_view rest = full;
    if (!section.empty()) {
      if (full.size() <= section.size() + 1 || full.substr(0, section.size()) != section || full[section.size()] != '.')
        return;
      rest = full.substr(section.size() + 1);
    }
    std::string head(rest.substr(0, rest.find('.')));
    if (std::find(names.begin(), names.end(), head) == names.end()) names.push_back(head);
  };
  for (const auto& spec : key_specs()) add(spec.key);
  return join(names, ", ");
}

std::optional<std::string> resolve_key(std::string_view key, bool allow_bare, const std::string& origin) {
  if (find_key(key)) return std::string(key);
  if (!allow_bare || key.empty()) return std::nullopt;
  std::vector<std::string> matches;
  for (const auto& spec : key_specs()) {
    std::string_view full = spec.key;
    if (full.size() > key.size() && full.substr(full.size() - key.size()) == key &&
        full[full.size() - key.size() - 1] == '.')
      matches.push_back(spec.key);
  }
  if (matches.size() > 1)
    core::fail(core::ErrorCode::kInvalidArgument, "ambiguous key \"" + std::string(key) + "\" (" + origin +
                                                      "): it matches " + join(matches, ", ") + "; give the full key");
  if (matches.empty()) return std::nullopt;
  return matches.front();
}

std::string suggestion_for(std::string_view unknown) {
  std::vector<std::string> candidates;
  for (const auto& spec : key_specs()) candidates.push_back(spec.key);
  for (const auto& s : sections()) candidates.push_back(s);

  // The right name in the wrong place (e.g. a top-level `snr_min` in YAML): suggest where it lives.
  std::string_view tail = last_component(unknown);
  std::vector<std::string> same_name;
  for (const auto& c : candidates)
    if (last_component(c) == tail && c != unknown) same_name.push_back(c);
  if (same_name.size() == 1) return "; did you mean \"" + same_name.front() + "\"?";

  // Otherwise a typo: compare whole keys, and bare names with bare names.
  const bool bare = unknown.find('.') == std::string_view::npos;
  const std::size_t limit = std::min<std::size_t>(2, tail.size() / 2);
  std::size_t best = limit + 1;
  std::vector<std::string> closest;
  for (const auto& c : candidates) {
    std::size_t d = edit_distance(unknown, c);
    if (bare) d = std::min(d, edit_distance(unknown, last_component(c)));
    if (d < best) {
      best = d;
      closest.clear();
    }
    if (d == best) closest.push_back(c);
  }
  if (closest.empty() || best > limit) return "";
  std::string out;
  for (std::size_t i = 0; i < closest.size() && i < 3; ++i)
    out += (i == 0 ? "" : " or ") + ("\"" + closest[i] + "\"");
  return "; did you mean " + out + "?";
}

std::optional<Problem> find_problem(const Settings& settings) {
  for (const auto& spec : key_specs())
    if (!spec.valid(settings)) return Problem{&spec};
  return std::nullopt;
}

std::string problem_message(const KeySpec& spec, const Settings& settings,
                            const std::function<std::string(const std::string&)>& origin_of) {
  auto with_origin = [&](const KeySpec& k) {
    std::string text = k.key + " = " + k.yaml_value(settings);
    std::string origin = origin_of(k.key);
    return origin.empty() ? text : text + " (" + origin + ")";
  };
  std::string message = with_origin(spec) + ": must be " + spec.allowed;
  if (spec.key == "fpfs.sigma_shapelets" && settings.observation.pixel_scale)
    message += " (npix * pixel_scale / 4 = " +
               format_double(settings.fpfs.npix * *settings.observation.pixel_scale / 4.0) + " arcsec)";
  if (const KeySpec* related = spec.related_key.empty() ? nullptr : find_key(spec.related_key))
    message += "; " + with_origin(*related);
  return message;
}

}  // namespace anacal::config::detail
