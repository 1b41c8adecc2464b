#include "host/pipeline/config.hpp"

#include "host/io/atomic_write.hpp"
#include "host/io/input_error.hpp"
#include "host/pipeline/config_keys.hpp"
#include "shaders/splat/splat_shared.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace e2egs::host::pipeline {

// The preset texts (config_presets.cpp).
namespace detail {
const std::vector<std::pair<std::string, std::string>>& preset_texts();
}

namespace {

using detail::Choices;
using detail::IntLimits;
using detail::Limits;

std::string format_real(double v) {
  std::string s = fmt::format("{}", v);
  // TOML needs a '.' or exponent for a float: "1" would read back as an integer.
  if (s.find_first_of(".eE") == std::string::npos && s.find_first_not_of("-0123456789") == std::string::npos)
    s += ".0";
  return s;
}

// 1e12, not 1000000000000.
std::string limit_number(double v) {
  if (!(std::fabs(v) >= 1e5)) return fmt::format("{}", v);
  std::string s = fmt::format("{:g}", v);  // "1e+12"
  const size_t e = s.find("e+");
  if (e != std::string::npos) s.replace(e, 2, "e");
  while (e != std::string::npos && e + 1 < s.size() - 1 && s[e + 1] == '0') s.erase(e + 1, 1);
  return s;
}

std::string limits_text(const Limits& l) {
  if (std::isinf(l.hi)) return fmt::format("{} {}", l.lo_open ? ">" : ">=", limit_number(l.lo));
  return fmt::format("{}{}, {}{}", l.lo_open ? "(" : "[", limit_number(l.lo), limit_number(l.hi),
                     l.hi_open ? ")" : "]");
}

std::string limits_text(const IntLimits& l) {
  if (l.hi == INT64_MAX) return fmt::format(">= {}", l.lo);
  return fmt::format("[{}, {}]", l.lo, l.hi);
}

template <typename E, size_t N>
std::string choice_name(E value, const Choices<E, N>& choices) {
  for (const auto& [name, e] : choices)
    if (e == value) return name;
  return "?";
}

template <typename E, size_t N>
std::string choice_list(const Choices<E, N>& choices, const char* separator) {
  std::string names;
  for (const auto& [name, e] : choices) names += (names.empty() ? "" : separator) + std::string(name);
  return names;
}

// The names of every section and key, for rejecting unknown ones before reading.
struct KeyNames {
  std::map<std::string, std::set<std::string>> keys;
  std::string current;
  void section(const char* name, const char*) { keys[current = name]; }
  template <typename T> void real(const char* k, T&, const Limits&, const char*) { keys[current].insert(k); }
  template <typename T> void integer(const char* k, T&, const IntLimits&, const char*) { keys[current].insert(k); }
  template <typename T> void boolean(const char* k, T&, const char*) { keys[current].insert(k); }
  template <typename T, typename E, size_t N>
  void choice(const char* k, T&, const Choices<E, N>&, const char*) { keys[current].insert(k); }
};

const KeyNames& key_names() {
  static const KeyNames names = [] {
    KeyNames n;
    const Config c;
    detail::visit_config(c, n);
    return n;
  }();
  return names;
}

// Where a value came from: the --set argument that gave it, else the file and line.
class Locator {
 public:
  Locator(std::string source, std::map<std::string, std::string> overrides)
      : source_(std::move(source)), overrides_(std::move(overrides)) {}
  [[noreturn]] void fail(const toml::node* node, const std::string& key, const std::string& what) const {
    const auto o = overrides_.find(key);
    if (o != overrides_.end()) throw InputError(fmt::format("--set {}={}: '{}' {}", key, o->second, key, what));
    // A section that only a --set argument made (--set foo.bar=1) has no line in any file.
    const bool from_file = node && node->source().begin;
    const auto in_section = overrides_.lower_bound(key + ".");
    if (!from_file && in_section != overrides_.end() && in_section->first.rfind(key + ".", 0) == 0)
      throw InputError(fmt::format("--set {}={}: '{}' {}", in_section->first, in_section->second, key, what));
    if (node) throw InputError(fmt::format("{}:{}: '{}' {}", source_, node->source().begin.line, key, what));
    throw InputError(fmt::format("{}: '{}' {}", source_, key, what));
  }

 private:
  std::string source_;
  std::map<std::string, std::string> overrides_;
};

// Keys renamed after configs with the former name were written (a run's config.toml, scripts):
// section, former name, name. The former name still reads; both in one section is an error.
constexpr std::array<std::array<const char*, 3>, 1> kFormerKeyNames{{{"loss", "edge_weighted", "edge"}}};

// The former name of `section`.`key`, or nullptr.
const char* former_key_name(std::string_view section, std::string_view key) {
  for (const auto& [s, former, name] : kFormerKeyNames)
    if (section == s && key == name) return former;
  return nullptr;
}

// The name that `section`.`key` is the former name of, or nullptr.
const char* renamed_key_name(std::string_view section, std::string_view key) {
  for (const auto& [s, former, name] : kFormerKeyNames)
    if (section == s && key == former) return name;
  return nullptr;
}

class Reader {
 public:
  Reader(const toml::table& root, const Locator& locator) : root_(root), locator_(locator) {}

  void section(const char* name, const char*) {
    section_ = name;
    const toml::node* node = root_.get(name);
    table_ = node ? node->as_table() : nullptr;
  }
  template <typename T>
  void real(const char* key, T& value, const Limits& l, const char*) {
    const toml::node* node = find(key);
    if (!node) return;
    // Integers are accepted where numbers are expected ("duration = 1").
    const std::optional<double> v = node->is_number() ? node->value<double>() : std::nullopt;
    if (!v || !std::isfinite(*v)) fail(node, key, "must be a number");
    const bool low = l.lo_open ? !(*v > l.lo) : !(*v >= l.lo), high = l.hi_open ? !(*v < l.hi) : !(*v <= l.hi);
    if (low || high) fail(node, key, fmt::format("must be {}, got {}", range_words(limits_text(l)), *v));
    value = *v;
  }
  template <typename T>
  void integer(const char* key, T& value, const IntLimits& l, const char*) {
    const toml::node* node = find(key);
    if (!node) return;
    if (!node->is_integer()) fail(node, key, "must be an integer");
    const int64_t v = *node->value<int64_t>();
    if (v < l.lo || v > l.hi) fail(node, key, fmt::format("must be {}, got {}", range_words(limits_text(l)), v));
    value = static_cast<T>(v);
  }
  template <typename T>
  void boolean(const char* key, T& value, const char*) {
    const toml::node* node = find(key);
    if (!node) return;
    if (!node->is_boolean()) fail(node, key, "must be true or false");
    value = *node->value<bool>();
  }
  template <typename T, typename E, size_t N>
  void choice(const char* key, T& value, const Choices<E, N>& choices, const char*) {
    const toml::node* node = find(key);
    if (!node) return;
    if (!node->is_string()) fail(node, key, fmt::format("must be a string, one of {}", choice_list(choices, ", ")));
    const std::string s = *node->value<std::string>();
    for (const auto& [name, e] : choices)
      if (s == name) {
        value = e;
        return;
      }
    fail(node, key, fmt::format("must be one of {}, got '{}'", choice_list(choices, ", "), s));
  }

  [[noreturn]] void fail(const toml::node* node, const char* key, const std::string& what) const {
    const char* former = former_key_name(section_, key);
    const bool as_former = former && table_ && node && table_->get(former) == node;
    locator_.fail(node, section_ + "." + (as_former ? former : key), what);
  }

 private:
  static std::string range_words(const std::string& range) {
    return range[0] == '[' || range[0] == '(' ? "in " + range : range;
  }
  const toml::node* find(const char* key) const {
    if (!table_) return nullptr;
    if (const toml::node* node = table_->get(key)) return node;
    const char* former = former_key_name(section_, key);
    return former ? table_->get(former) : nullptr;
  }

  const toml::table& root_;
  const Locator& locator_;
  std::string section_;
  const toml::table* table_ = nullptr;
};

class Writer {
 public:
  std::string text = "# E2EGS reconstruction configuration: every key, documented in docs/config.md.\n";
  void section(const char* name, const char* doc) { text += fmt::format("\n# {}\n[{}]\n", doc, name); }
  template <typename T>
  void real(const char* key, const T& value, const Limits&, const char* doc) { put(key, format_real(value), doc); }
  template <typename T>
  void integer(const char* key, const T& value, const IntLimits&, const char* doc) {
    put(key, fmt::format("{}", value), doc);
  }
  template <typename T>
  void boolean(const char* key, const T& value, const char* doc) { put(key, value ? "true" : "false", doc); }
  template <typename T, typename E, size_t N>
  void choice(const char* key, const T& value, const Choices<E, N>& choices, const char* doc) {
    put(key, fmt::format("\"{}\"", choice_name<E>(value, choices)), doc);
  }

 private:
  void put(const char* key, const std::string& value, const char* doc) {
    text += fmt::format("# {}\n{} = {}\n", doc, key, value);
  }
};

class Lister {
 public:
  std::vector<ConfigKey> keys;
  void section(const char* name, const char*) { section_ = name; }
  template <typename T>
  void real(const char* key, const T& value, const Limits& l, const char* doc) {
    keys.push_back({section_ + "." + key, "number", limits_text(l), format_real(value), doc});
  }
  template <typename T>
  void integer(const char* key, const T& value, const IntLimits& l, const char* doc) {
    keys.push_back({section_ + "." + key, "integer", limits_text(l), fmt::format("{}", value), doc});
  }
  template <typename T>
  void boolean(const char* key, const T& value, const char* doc) {
    keys.push_back({section_ + "." + key, "boolean", "", value ? "true" : "false", doc});
  }
  template <typename T, typename E, size_t N>
  void choice(const char* key, const T& value, const Choices<E, N>& choices, const char* doc) {
    keys.push_back({section_ + "." + key, choice_list(choices, "|"), "", fmt::format("\"{}\"", choice_name<E>(value, choices)),
                    doc});
  }

 private:
  std::string section_;
};

void reject_unknown(const toml::table& root, const Locator& locator) {
  const auto& names = key_names().keys;
  for (const auto& [k, node] : root) {
    const std::string section(k.str());
    if (section == "preset") continue;
    const auto known = names.find(section);
    if (known == names.end()) locator.fail(&node, section, "is not a known config section");
    const toml::table* table = node.as_table();
    if (!table) locator.fail(&node, section, "must be a table (a [section])");
    for (const auto& [key, value] : *table) {
      const std::string name(key.str());
      if (known->second.count(name)) continue;
      const char* renamed = renamed_key_name(section, name);
      if (!renamed) locator.fail(&value, section + "." + name, "is not a known config key");
      if (table->get(renamed))
        locator.fail(&value, section + "." + name,
                     fmt::format("is the former name of '{}.{}'; give one of them", section, renamed));
    }
  }
}

// Constraints between two keys, reported at the key the user gave, so that the message points at the
// line or --set argument to change: the second key of the pair when both or neither were given.
void check_consistency(const Config& c, const toml::table& root, const Locator& locator) {
  auto node_of = [&](const std::string& name) -> const toml::node* {
    const size_t dot = name.find('.');
    const toml::node* s = root.get(name.substr(0, dot));
    return s && s->as_table() ? s->as_table()->get(name.substr(dot + 1)) : nullptr;
  };
  // `relation` reads "second <relation> first", `inverse` the same constraint as "first <inverse> second";
  // a relation "0 or ..." lets the second key be 0 (the first one's value).
  auto require = [&](bool holds, const std::string& first, auto first_value, const std::string& second,
                     auto second_value, std::string_view relation, const char* inverse) {
    if (holds) return;
    const std::string zero = relation.rfind("0 or", 0) == 0 ? fmt::format(", or {} must be 0", second) : "";
    if (!node_of(second) && node_of(first))
      locator.fail(node_of(first), first,
                   fmt::format("({}) must be {} {} ({}){}", first_value, inverse, second, second_value, zero));
    locator.fail(node_of(second), second,
                 fmt::format("({}) must be {} {} ({})", second_value, relation, first, first_value));
  };
  require(c.window.dt_max >= c.window.dt_min, "window.dt_min", c.window.dt_min, "window.dt_max", c.window.dt_max, ">=",
          "<=");
  require(c.window.events_max >= c.window.events_min, "window.events_min", c.window.events_min, "window.events_max",
          c.window.events_max, ">=", "<=");
  // In these three a 0 defers to another key, so only a positive value is held to the first key.
  require(c.tracking.events_max == 0 || c.tracking.events_max >= c.window.events_min, "window.events_min",
          c.window.events_min, "tracking.events_max", c.tracking.events_max, "0 or >=", "<=");
  require(c.window.mapping_events_max == 0 || c.window.mapping_events_max >= c.window.events_min, "window.events_min",
          c.window.events_min, "window.mapping_events_max", c.window.mapping_events_max, "0 or >=", "<=");
  require(c.init.depth_max > c.init.depth_min, "init.depth_min", c.init.depth_min, "init.depth_max", c.init.depth_max,
          ">", "<");
  require(c.densify.max_gaussians >= c.init.gaussians, "init.gaussians", c.init.gaussians, "densify.max_gaussians",
          c.densify.max_gaussians, ">=", "<=");
  require(c.mapping.max_gaussians == 0 || c.mapping.max_gaussians >= c.densify.max_gaussians,
          "densify.max_gaussians", c.densify.max_gaussians, "mapping.max_gaussians", c.mapping.max_gaussians,
          "0 or >=", "<=");
  if (c.render.tile_size != 0 && !shared::splat_tile_size_supported(c.render.tile_size))
    locator.fail(node_of("render.tile_size"), "render.tile_size",
                 fmt::format("({}) must be 0 (by device), 8 or 16", c.render.tile_size));
  // A factor of 1 or below would call an ordinary iteration's noise an explosion.
  if (c.run.divergence_factor != 0 && !(c.run.divergence_factor > 1))
    locator.fail(node_of("run.divergence_factor"), "run.divergence_factor",
                 fmt::format("({}) must be 0 (off) or > 1", c.run.divergence_factor));
}

// Writes "section.key = value" into `root`; the key must name a section and a key.
void apply_override(toml::table& root, const std::string& key, const std::string& value) {
  const size_t dot = key.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == key.size() || key.find('.', dot + 1) != std::string::npos)
    throw InputError(fmt::format("--set {}={}: expected section.key=value, e.g. loss.beta=2", key, value));
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, std::string_view("--set"));
  } catch (const toml::parse_error& e) {
    // A bare word (init.mode=random) is the string it spells, as a user would mean it; the key's
    // own check still rejects a word it does not accept.
    const bool bare_word = !value.empty() && value.find_first_of("\"'=[]{}#\\\n") == std::string::npos;
    if (!bare_word)
      throw InputError(fmt::format("--set {}={}: not a TOML value ({}); strings need quotes, e.g. "
                                   "window.mode='\"time\"'",
                                   key, value, e.description()));
    parsed.insert_or_assign("v", value);
  }
  const std::string section = key.substr(0, dot);
  toml::node* child = root.get(section);
  if (!child) child = &root.insert_or_assign(section, toml::table{}).first->second;
  if (!child->is_table()) throw InputError(fmt::format("--set {}={}: '{}' is not a table", key, value, section));
  toml::table& table = *child->as_table();
  const std::string name = key.substr(dot + 1);
  table.insert_or_assign(name, *parsed.get("v"));
  // The setting's other name, in a file, is what this replaces.
  const char* other = former_key_name(section, name);
  if (!other) other = renamed_key_name(section, name);
  if (other) table.erase(other);
}

Config parse_on(Config base, std::string_view text, const std::string& source, const Overrides& overrides,
                bool allow_preset) {
  toml::table root;
  try {
    root = toml::parse(text, std::string_view(source));
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}: {}", source, e.source().begin.line, e.description()));
  }
  std::map<std::string, std::string> set_text;
  for (const auto& [key, value] : overrides) {
    apply_override(root, key, value);
    set_text[key] = value;
  }
  const Locator locator(source, set_text);
  if (const toml::node* preset = root.get("preset")) {
    if (!allow_preset) locator.fail(preset, "preset", "cannot appear in a preset");
    if (!preset->is_string()) locator.fail(preset, "preset", "must be a string");
    const std::string name = *preset->value<std::string>();
    bool found = false;
    for (const auto& [n, preset_text] : detail::preset_texts())
      if (n == name) {
        base = parse_on(Config{}, preset_text, "preset " + n, {}, false);
        found = true;
      }
    if (!found)
      locator.fail(preset, "preset", fmt::format("must be one of {}, got '{}'", fmt::join(preset_names(), ", "), name));
  }
  reject_unknown(root, locator);
  Reader reader(root, locator);
  detail::visit_config(base, reader);
  check_consistency(base, root, locator);
  return base;
}

}  // namespace

Overrides parse_set_arguments(const std::vector<std::string>& sets) {
  Overrides out;
  for (const std::string& s : sets) {
    const size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError(fmt::format("--set '{}': expected section.key=value, e.g. loss.beta=2", s));
    out.emplace_back(s.substr(0, eq), s.substr(eq + 1));
  }
  return out;
}

std::vector<std::string> preset_names() {
  std::vector<std::string> names;
  for (const auto& [name, text] : detail::preset_texts()) names.push_back(name);
  return names;
}

Config preset_config(std::string_view name, const Overrides& overrides) {
  const std::vector<std::string> names = preset_names();
  if (std::find(names.begin(), names.end(), name) == names.end())
    throw InputError(fmt::format("--preset {}: not a preset; one of {}", name, fmt::join(names, ", ")));
  return parse_on(Config{}, fmt::format("preset = \"{}\"\n", name), fmt::format("preset {}", name), overrides, true);
}

Config parse_config(std::string_view toml_text, const std::string& source_name, const Overrides& overrides) {
  return parse_on(Config{}, toml_text, source_name, overrides, true);
}

Config load_config(const std::filesystem::path& path, const Overrides& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_in_file(path, "cannot open config file");
  std::stringstream text;
  text << in.rdbuf();
  return parse_config(text.str(), path.string(), overrides);
}

std::string config_to_toml(const Config& config) {
  Writer writer;
  detail::visit_config(config, writer);
  return writer.text;
}

void write_config(const std::filesystem::path& path, const Config& config) {
  const std::string text = config_to_toml(config);
  write_atomically(path, [&](const std::filesystem::path& temporary) {
    std::FILE* f = std::fopen(temporary.c_str(), "w");
    if (!f) throw_in_file(path, fmt::format("cannot create: {}", std::strerror(errno)));
    std::fwrite(text.data(), 1, text.size(), f);
    const bool failed = std::ferror(f) != 0;
    if (std::fclose(f) != 0 || failed) throw_in_file(path, fmt::format("cannot write: {}", std::strerror(errno)));
  });
}

std::vector<ConfigKey> config_keys() {
  Lister lister;
  const Config defaults;
  detail::visit_config(defaults, lister);
  return lister.keys;
}

void check_fits_sensor(const Config& c, uint32_t width, uint32_t height) {
  if (c.edges.patch_size > std::min(width, height))
    throw InputError(fmt::format("'edges.patch_size' ({}) exceeds the {}x{} sensor: a patch must fit in the image",
                                 c.edges.patch_size, width, height));
}

EdgeMapParams edge_map_params(const Config& c) {
  EdgeMapParams p;
  p.windows = c.edges.windows;
  p.patch_size = c.edges.patch_size;
  p.overlap = c.edges.overlap;
  p.sigma = c.edges.sigma;
  p.rule = c.edges.rule;
  p.mad_k = c.edges.mad_k;
  p.noise_k = c.edges.noise_k;
  p.pixel_k = c.edges.pixel_k;
  p.sigma_post = c.edges.sigma_post;
  p.closing_radius = c.edges.closing_radius;
  return p;
}

EdgeInitParams edge_init_params(const Config& c) {
  EdgeInitParams p;
  p.total = c.init.gaussians;
  p.edge_ratio = c.init.r_edge;
  p.edge_threshold = c.edge_init.edge_threshold;
  p.neighbours = c.edge_init.knn;
  p.tile_size = c.edge_init.tile;
  p.angle_threshold_deg = c.edge_init.angle_threshold;
  p.max_depth = c.edge_init.max_depth;
  p.depth_min = c.init.depth_min;
  p.depth_max = c.init.depth_max;
  p.opacity = c.edge_init.opacity;
  p.dc = c.edge_init.f_dc;
  p.seed = c.run.seed;
  return p;
}

}  // namespace e2egs::host::pipeline
