#include "host/sim/scene.hpp"

#include "host/io/input_error.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace e2egs::host::sim {
namespace {

// The --set arguments by key ("objects[2].texture"), so that an error in a value they gave names the
// argument rather than a line of the file that does not hold it.
using OverrideText = std::map<std::string, std::string>;

// Reads the keys of one TOML table, remembering which were read so that unknown keys (typos)
// are reported instead of silently ignored.
class TableReader {
 public:
  TableReader(const toml::table& table, std::string path, const std::string& source, const OverrideText& overrides)
      : table_(table), path_(std::move(path)), source_(source), overrides_(overrides) {}

  [[noreturn]] void fail(const toml::node* node, const std::string& key, const std::string& what) const {
    fail_caused_by(key, node, key, what);
  }
  // An error of `key` that the value of `cause` (a key of this table) may have made: named by
  // cause's --set argument when it has one.
  [[noreturn]] void fail_caused_by(const std::string& cause, const toml::node* node, const std::string& key,
                                   const std::string& what) const {
    if (const auto o = overrides_.find(qualified(cause)); o != overrides_.end())
      throw InputError(fmt::format("--set {}={}: '{}' {}", o->first, o->second, qualified(key), what));
    const auto line = node ? node->source().begin.line : table_.source().begin.line;
    throw InputError(fmt::format("{}:{}: '{}' {}", source_, line, qualified(key), what));
  }
  std::string qualified(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  const toml::node* find(const std::string& key) {
    used_.insert(key);
    return table_.get(key);
  }

  double number(const std::string& key, double fallback, double min = -INFINITY, double max = INFINITY) {
    const toml::node* node = find(key);
    if (!node) return fallback;
    std::optional<double> v = node->value<double>();
    if (!v || !std::isfinite(*v)) fail(node, key, "must be a number");
    if (*v < min || *v > max) fail(node, key, fmt::format("must lie in [{}, {}], got {}", min, max, *v));
    return *v;
  }
  double positive(const std::string& key, double fallback, double max = INFINITY) {
    const double v = number(key, fallback);
    if (!(v > 0)) fail(find(key), key, fmt::format("must be positive, got {}", v));
    if (v > max) fail(find(key), key, fmt::format("must be at most {}, got {}", max, v));
    return v;
  }
  uint32_t count(const std::string& key, uint32_t fallback, uint32_t min, uint32_t max) {
    const toml::node* node = find(key);
    if (!node) return fallback;
    std::optional<int64_t> v = node->value<int64_t>();
    if (!v || node->type() != toml::node_type::integer) fail(node, key, "must be an integer");
    if (*v < min || *v > max) fail(node, key, fmt::format("must lie in [{}, {}], got {}", min, max, *v));
    return static_cast<uint32_t>(*v);
  }
  std::string text(const std::string& key, const std::string& fallback) {
    const toml::node* node = find(key);
    if (!node) return fallback;
    if (!node->is_string()) fail(node, key, "must be a string");
    return *node->value<std::string>();
  }
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& fallback) {
    const toml::node* node = find(key);
    if (!node) return fallback;
    const toml::array* a = node->as_array();
    if (!a || a->size() != 3) fail(node, key, "must be an array of 3 numbers");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      std::optional<double> x = (*a)[static_cast<size_t>(i)].value<double>();
      if (!x || !std::isfinite(*x)) fail(node, key, "must be an array of 3 numbers");
      v[i] = *x;
    }
    return v;
  }
  template <typename Enum>
  Enum choice(const std::string& key, Enum fallback, std::initializer_list<std::pair<const char*, Enum>> options) {
    const toml::node* node = find(key);
    if (!node) return fallback;
    const std::string value = text(key, "");
    std::string names;
    for (const auto& [name, e] : options) {
      if (value == name) return e;
      names += (names.empty() ? "" : ", ") + std::string(name);
    }
    fail(node, key, fmt::format("must be one of {}, got '{}'", names, value));
  }
  const toml::table* subtable(const std::string& key) {
    const toml::node* node = find(key);
    if (!node) return nullptr;
    if (!node->is_table()) fail(node, key, "must be a table");
    return node->as_table();
  }
  const toml::array* array(const std::string& key) {
    const toml::node* node = find(key);
    if (!node) return nullptr;
    if (!node->is_array()) fail(node, key, "must be an array");
    return node->as_array();
  }

  void reject_unknown_keys() const {
    for (const auto& [key, node] : table_)
      if (!used_.count(std::string(key.str()))) fail(&node, std::string(key.str()), "is not a known scene key");
  }

 private:
  const toml::table& table_;
  std::string path_;
  const std::string& source_;
  const OverrideText& overrides_;
  std::set<std::string> used_;
};

SceneObject read_object(TableReader& r) {
  SceneObject o;
  o.kind = r.choice<PrimitiveKind>("kind", PrimitiveKind::Box,
                                   {{"room", PrimitiveKind::Room}, {"box", PrimitiveKind::Box}, {"sphere", PrimitiveKind::Sphere}});
  o.center = r.vec3("center", o.center);
  o.size = r.vec3("size", o.size);
  if (o.size.minCoeff() <= 0) r.fail(r.find("size"), "size", "must be positive in every axis");
  o.radius = r.positive("radius", o.radius);
  o.yaw_degrees = r.number("yaw", 0);
  o.texture = r.choice<TextureKind>("texture", TextureKind::Constant,
                                    {{"constant", TextureKind::Constant}, {"step", TextureKind::Step},
                                     {"gradient", TextureKind::Gradient}, {"checker", TextureKind::Checker},
                                     {"stripes", TextureKind::Stripes}, {"noise", TextureKind::Noise},
                                     {"dots", TextureKind::Dots}, {"glyphs", TextureKind::Glyphs}});
  o.texture_scale = r.positive("texture_scale", o.texture_scale);
  o.texture_angle_degrees = r.number("texture_angle", 0);
  o.albedo = r.number("albedo", o.albedo, 0, 1);
  o.contrast = r.number("contrast", o.contrast, 0, 1);
  o.seed = r.count("seed", 0, 0, UINT32_MAX);
  r.reject_unknown_keys();
  return o;
}

Keyframe read_keyframe(TableReader& r) {
  Keyframe k;
  k.t = r.number("t", NAN);
  if (!std::isfinite(k.t)) r.fail(nullptr, "t", "is required");
  k.position = r.vec3("position", k.position);
  k.look_at = r.vec3("look_at", k.look_at);
  k.roll_degrees = r.number("roll", 0, -180, 180);
  if ((k.look_at - k.position).norm() < 1e-6) r.fail(r.find("look_at"), "look_at", "must differ from position");
  r.reject_unknown_keys();
  return k;
}

// Writes "a.b.c = value" into `root`, creating tables on the way.
void apply_override(toml::table& root, const std::string& key, const std::string& value) {
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, std::string_view("--set"));
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("--set {}={}: not a TOML value ({})", key, value, e.description()));
  }
  toml::table* table = &root;
  std::stringstream parts(key);
  std::string part, next;
  std::getline(parts, part, '.');
  while (std::getline(parts, next, '.')) {
    // "name[i]" steps into element i of an array of tables.
    const size_t bracket = part.find('[');
    if (bracket != std::string::npos && part.back() == ']') {
      const std::string name = part.substr(0, bracket);
      size_t index = 0;
      try {
        index = std::stoul(part.substr(bracket + 1, part.size() - bracket - 2));
      } catch (const std::exception&) {
        throw InputError(fmt::format("--set {}: bad index in '{}'", key, part));
      }
      toml::array* array = table->get(name) ? table->get(name)->as_array() : nullptr;
      if (!array || index >= array->size() || !(*array)[index].is_table())
        throw InputError(fmt::format("--set {}: the scene has no table {}", key, part));
      table = (*array)[index].as_table();
    } else {
      toml::node* child = table->get(part);
      if (!child) child = &table->insert_or_assign(part, toml::table{}).first->second;
      if (!child->is_table()) throw InputError(fmt::format("--set {}: '{}' is not a table", key, part));
      table = child->as_table();
    }
    part = next;
  }
  if (part.empty()) throw InputError(fmt::format("--set '{}': empty key", key));
  table->insert_or_assign(part, *parsed.get("v"));
}

}  // namespace

Scene parse_scene(std::string_view toml_text, const std::string& source,
                  const std::vector<std::pair<std::string, std::string>>& overrides) {
  toml::table root;
  try {
    root = toml::parse(toml_text, std::string_view(source));
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}: {}", source, e.source().begin.line, e.description()));
  }
  OverrideText override_text;
  for (const auto& [key, value] : overrides) {
    apply_override(root, key, value);
    override_text[key] = value;
  }

  Scene s;
  TableReader top(root, "", source, override_text);
  s.name = top.text("name", "scene");
  s.duration = top.positive("duration", s.duration);
  s.seed = top.count("seed", s.seed, 0, UINT32_MAX);
  // Bounded so that a slip of the keyboard cannot fill the disk with frames or the memory with poses.
  s.frame_rate = top.positive("frame_rate", s.frame_rate, 1000);
  s.groundtruth_rate = top.positive("groundtruth_rate", s.groundtruth_rate, 100000);

  if (const toml::table* t = top.subtable("camera")) {
    TableReader r(*t, "camera", source, override_text);
    s.width = r.count("width", s.width, 8, 4096);
    s.height = r.count("height", s.height, 8, 4096);
    s.fx = r.positive("fx", s.fx);
    s.fy = r.positive("fy", s.fy);
    s.cx = r.number("cx", (s.width - 1) / 2.0);  // OpenCV: integer coordinates are pixel centres
    s.cy = r.number("cy", (s.height - 1) / 2.0);
    r.reject_unknown_keys();
  }
  if (const toml::table* t = top.subtable("sensor")) {
    TableReader r(*t, "sensor", source, override_text);
    const double c = r.number("contrast_threshold", s.sensor.contrast_positive, 0.01, 5);
    s.sensor.contrast_positive = r.number("contrast_positive", c, 0.01, 5);
    s.sensor.contrast_negative = r.number("contrast_negative", c, 0.01, 5);
    s.sensor.threshold_sigma = r.number("threshold_sigma", 0, 0, 1);
    s.sensor.refractory = r.number("refractory", 0, 0, 1);
    s.sensor.shot_noise_rate = r.number("shot_noise_rate", 0, 0, 1e4);
    s.sensor.leak_rate = r.number("leak_rate", 0, 0, 1e3);
    s.sensor.log = r.choice<LogMode>("log", LogMode::Plain, {{"log", LogMode::Plain}, {"linlog", LogMode::LinLog}});
    s.sensor.log_eps = r.number("log_eps", s.sensor.log_eps, 1e-9, 1);
    r.reject_unknown_keys();
  }
  if (const toml::table* t = top.subtable("render")) {
    TableReader r(*t, "render", source, override_text);
    s.render.supersample = r.count("supersample", s.render.supersample, 1, 8);
    s.render.ambient = r.number("ambient", s.render.ambient, 0, 1);
    const Eigen::Vector3d light = r.vec3("light", s.render.light);
    if (light.norm() < 1e-9) r.fail(r.find("light"), "light", "must be a non-zero direction");
    s.render.light = light.normalized();
    s.render.max_pixel_motion = r.number("max_pixel_motion", s.render.max_pixel_motion, 0.01, 4);
    s.render.min_step = r.number("min_step", s.render.min_step, 1e-7, 1);
    s.render.max_step = r.number("max_step", s.render.max_step, s.render.min_step, 1);
    r.reject_unknown_keys();
  }
  if (const toml::array* a = top.array("keyframes")) {
    for (size_t i = 0; i < a->size(); ++i) {
      const toml::table* t = (*a)[i].as_table();
      if (!t) top.fail(&(*a)[i], fmt::format("keyframes[{}]", i), "must be a table");
      TableReader r(*t, fmt::format("keyframes[{}]", i), source, override_text);
      s.keyframes.push_back(read_keyframe(r));
      if (i > 0 && !(s.keyframes[i].t > s.keyframes[i - 1].t))
        r.fail(t->get("t"), "t", "must be later than the previous keyframe's");
    }
  }
  if (const toml::array* a = top.array("objects")) {
    for (size_t i = 0; i < a->size(); ++i) {
      const toml::table* t = (*a)[i].as_table();
      if (!t) top.fail(&(*a)[i], fmt::format("objects[{}]", i), "must be a table");
      TableReader r(*t, fmt::format("objects[{}]", i), source, override_text);
      s.objects.push_back(read_object(r));
    }
  }
  top.reject_unknown_keys();

  if (s.keyframes.size() < 2) top.fail(nullptr, "keyframes", "needs at least two keyframes");
  if (s.keyframes.front().t > 0 || s.keyframes.back().t < s.duration)
    top.fail_caused_by("duration", nullptr, "keyframes", fmt::format("must span [0, duration = {}] s", s.duration));
  if (s.objects.empty()) top.fail(nullptr, "objects", "needs at least one object");
  if (s.objects.size() > 64) top.fail(nullptr, "objects", fmt::format("holds {} objects; at most 64", s.objects.size()));
  return s;
}

Scene load_scene(const std::filesystem::path& path, const std::vector<std::pair<std::string, std::string>>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_in_file(path, "cannot open scene file");
  std::stringstream text;
  text << in.rdbuf();
  return parse_scene(text.str(), path.string(), overrides);
}

}  // namespace e2egs::host::sim
