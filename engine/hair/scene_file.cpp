// The scene file reader. A Reader walks one JSON object with its dotted path, takes each known
// field with its type and range, and at the end rejects any field it was not asked for.
#include "scene_file.h"

#include "shared.h"
#include "strand_files.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>

namespace hair {

std::string positiveFloatError(double number, const std::string& given) {
  float single = float(number);
  std::ostringstream message;
  message << std::setprecision(2);
  if (std::isinf(single))
    message << given << " is too large for the GPU's 32-bit float (largest " << std::numeric_limits<float>::max()
            << ")";
  else if (!std::isnormal(single))
    message << given << " is too small for the GPU's 32-bit float (smallest normal "
            << std::numeric_limits<float>::min() << ")";
  return message.str();
}

namespace {

using nlohmann::json;

constexpr uint64_t kMaxParticles = 1ull << 26;

constexpr size_t kShortText = 40;

// Appends `text` as a JSON string, cut after the quoted length (at a whole UTF-8 character).
void appendShortString(const std::string& text, std::string& out) {
  size_t cut = std::min(text.size(), kShortText);
  while (cut > 0 && cut < text.size() && (uint8_t(text[cut]) & 0xC0) == 0x80)
    --cut;
  out += json(text.substr(0, cut)).dump(-1, ' ', false, json::error_handler_t::replace);
}

// Appends `value` as compact JSON until `out` is longer than an error quotes. A value of a million
// elements costs no more than a short one, and so does a deep one: each level adds a bracket, so
// the recursion ends within kShortText levels however deep the value is.
void appendShort(const json& value, std::string& out) {
  if (out.size() > kShortText) return;
  if (value.is_string()) return appendShortString(value.get_ref<const std::string&>(), out);
  if (!value.is_structured()) {
    out += value.dump();
    return;
  }
  out += value.is_array() ? '[' : '{';
  bool first = true;
  for (auto it = value.begin(); it != value.end() && out.size() <= kShortText; ++it) {
    if (!first) out += ',';
    first = false;
    if (value.is_object()) {
      appendShortString(it.key(), out);
      out += ':';
    }
    appendShort(it.value(), out);
  }
  out += value.is_array() ? ']' : '}';
}

// `value` as compact JSON, cut to kShortText characters, without ever writing all of it out.
std::string shortText(const json& value) {
  std::string text;
  appendShort(value, text);
  return text.size() > kShortText ? text.substr(0, kShortText - 3) + "..." : text;
}

class Reader {
public:
  Reader(const json& node, std::string path, std::string& error) : node_(node), path_(std::move(path)), error_(error) {}

  bool ok() const { return error_.empty(); }
  bool has(const char* key) const { return node_.contains(key); }

  void number(const char* key, double& out, double low, double high, bool lowOpen = false) {
    const json* value = take(key);
    if (!value) return;
    if (!value->is_number()) return fail(key, "must be a number (got " + shortText(*value) + ")");
    double number = value->get<double>();
    if (!std::isfinite(number)) return fail(key, "must be a finite number (got " + shortText(*value) + ")");
    if (number < low || number > high || (lowOpen && number == low)) {
      std::ostringstream range;
      range << "must be " << (lowOpen ? "greater than " : "at least ") << low << " and at most " << high << " (got "
            << shortText(*value) << ")";
      return fail(key, range.str());
    }
    if (lowOpen && low == 0.0)
      if (std::string error = positiveFloatError(number, shortText(*value)); !error.empty()) return fail(key, error);
    out = number;
  }

  void count(const char* key, uint32_t& out, uint64_t low, uint64_t high) {
    const json* value = take(key);
    if (!value) return;
    bool integer = value->is_number_integer() ||
                   (value->is_number_float() && std::floor(value->get<double>()) == value->get<double>());
    double number = value->is_number() ? value->get<double>() : 0.0;
    if (!integer || number < double(low) || number > double(high))
      return fail(key, "must be an integer from " + std::to_string(low) + " to " + std::to_string(high) + " (got " +
                           shortText(*value) + ")");
    out = uint32_t(number);
  }

  void boolean(const char* key, bool& out) {
    const json* value = take(key);
    if (!value) return;
    if (!value->is_boolean()) return fail(key, "must be true or false (got " + shortText(*value) + ")");
    out = value->get<bool>();
  }

  void string(const char* key, std::string& out) {
    const json* value = take(key);
    if (!value) return;
    if (!value->is_string() || value->get<std::string>().empty())
      return fail(key, "must be a non-empty string (got " + shortText(*value) + ")");
    out = value->get<std::string>();
  }

  void vec3(const char* key, glm::dvec3& out, double low = -1e4, double high = 1e4, bool nonZero = false) {
    const json* value = take(key);
    if (!value) return;
    if (!value->is_array() || value->size() != 3)
      return fail(key, "must be an array of 3 numbers (got " + shortText(*value) + ")");
    glm::dvec3 result;
    for (int i = 0; i < 3; ++i) {
      const json& component = (*value)[i];
      if (!component.is_number() || !std::isfinite(component.get<double>()) || component.get<double>() < low ||
          component.get<double>() > high) {
        std::ostringstream message;
        message << "[" << i << "] must be a finite number from " << low << " to " << high << " (got "
                << shortText(component) << ")";
        return fail(key, message.str());
      }
      result[i] = component.get<double>();
    }
    // A direction is normalized, in double: components as small as 1e-300 square to 0 there.
    if (nonZero && !(glm::length(result) > 0.0))
      return fail(key, "must not be the zero vector, nor so short that its length rounds to 0 (got " +
                           shortText(*value) + ")");
    out = result;
  }

  // One of `choices`; returns its index, or -1 when absent or wrong.
  int choice(const char* key, const std::vector<const char*>& choices) {
    const json* value = take(key);
    if (!value) return -1;
    std::string list;
    int index = 0;
    for (const char* name : choices) {
      if (value->is_string() && value->get<std::string>() == name) return index;
      list += std::string(index++ ? ", " : "") + "\"" + name + "\"";
    }
    fail(key, "must be one of " + list + " (got " + shortText(*value) + ")");
    return -1;
  }

  // A nested object: `read` gets a Reader for it.
  template <typename Read> void object(const char* key, Read read) {
    const json* value = take(key);
    if (!value) return;
    if (!value->is_object()) return fail(key, "must be an object (got " + shortText(*value) + ")");
    Reader child(*value, path(key), error_);
    read(child);
    child.finish();
  }

  // An array of objects: `read` gets a Reader for each element.
  template <typename Read> void array(const char* key, size_t maxCount, Read read) {
    const json* value = take(key);
    if (!value) return;
    if (!value->is_array()) return fail(key, "must be an array (got " + shortText(*value) + ")");
    if (value->size() > maxCount)
      return fail(key, "has " + std::to_string(value->size()) + " entries, at most " + std::to_string(maxCount));
    for (size_t i = 0; i < value->size() && ok(); ++i) {
      std::string element = path(key) + "[" + std::to_string(i) + "]";
      if (!(*value)[i].is_object()) return failAt(element, "must be an object (got " + shortText((*value)[i]) + ")");
      Reader child((*value)[i], element, error_);
      read(child, i);
      child.finish();
    }
  }

  void finish() {
    if (!ok()) return;
    for (auto it = node_.begin(); it != node_.end(); ++it)
      if (!taken_.count(it.key())) return failAt(path(it.key().c_str()), "unknown field");
  }

  void fail(const char* key, const std::string& message) { failAt(path(key), message); }
  void failAt(const std::string& where, const std::string& message) {
    if (ok()) error_ = where + ": " + message;
  }

private:
  const json* take(const char* key) {
    taken_.insert(key);
    if (!ok() || !node_.contains(key)) return nullptr;
    return &node_.at(key);
  }
  std::string path(const char* key) const { return path_.empty() ? key : path_ + "." + key; }

  const json& node_;
  std::string path_;
  std::string& error_;
  std::set<std::string> taken_;
};

void readTransform(Reader& r, Transform& transform) {
  r.number("scale", transform.scale, 0.0, 1e6, true);
  r.vec3("rotate_degrees", transform.rotateDegrees, -1e4, 1e4);
  r.vec3("translate", transform.translate);
}

void readStrands(Reader& r, StrandSettings& strands) {
  int source = r.choice("source", {"cap", "mesh", "file"});
  if (source >= 0) strands.source = StrandSource(source);
  r.count("count", strands.count, 1, kMaxParticles / 2);
  r.count("particles", strands.particlesPerStrand, 2, 4096);
  r.number("length", strands.lengthMeters, 0.0, 100.0, true);
  r.vec3("region_axis", strands.regionAxis, -1e4, 1e4, true);
  r.number("region_angle_degrees", strands.regionAngleDegrees, 0.0, 180.0, true);
  r.count("seed", strands.seed, 0, 0xFFFFFFFFu);
  r.count("pinned", strands.pinned, 1, 4096);
  r.string("file", strands.file);
  r.object("transform", [&](Reader& t) { readTransform(t, strands.transform); });
  if (r.ok() && strands.source == StrandSource::File && strands.file.empty())
    r.fail("file", "is required when strands.source is \"file\"");
  if (r.ok() && strands.source != StrandSource::File && r.has("file"))
    r.fail("file", "is only read when strands.source is \"file\"");
  if (r.ok() && strands.source != StrandSource::File && strands.pinned > strands.particlesPerStrand)
    r.fail("pinned", "must be at most strands.particles (" + std::to_string(strands.particlesPerStrand) + ") (got " +
                         std::to_string(strands.pinned) + ")");
  if (r.ok() && uint64_t(strands.count) * strands.particlesPerStrand > kMaxParticles)
    r.fail("count", std::to_string(uint64_t(strands.count) * strands.particlesPerStrand) +
                        " particles (count x particles) is more than the limit of " + std::to_string(kMaxParticles));
}

void readHead(Reader& r, Head& head) {
  int shape = r.choice("shape", {"sphere", "mesh", "none"});
  if (shape >= 0) head.shape = HeadShape(shape);
  r.number("radius", head.radiusMeters, 0.0, 1e3, true);
  r.string("mesh", head.mesh);
  r.object("transform", [&](Reader& t) { readTransform(t, head.transform); });
  r.vec3("color", head.color, 0.0, 100.0);
  if (r.ok() && head.shape == HeadShape::Mesh && head.mesh.empty())
    r.fail("mesh", "is required when head.shape is \"mesh\"");
}

void readSolver(Reader& r, Solver& solver) {
  r.boolean("simulate", solver.simulate);
  int method = r.choice("method", solverNames());
  if (method >= 0) solver.method = SolverMethod(method);
  r.number("dt", solver.frameSeconds, kMinFrameSeconds, 1.0);
  r.count("substeps", solver.substeps, 1, kMaxSubsteps);
  r.number("max_substep", solver.maxSubstepSeconds, 0.0, 1.0, true);
  r.number("damping", solver.damping, 0.0, 1.0);
  r.count("iterations", solver.iterations, 1, 1000);
  r.number("relaxation", solver.relaxation, 0.0, 2.0, true);
  r.number("stretch_compliance", solver.stretchCompliance, 0.0, 1e3);
  r.boolean("bending", solver.bending);
  r.number("bend_compliance", solver.bendCompliance, 0.0, 1e3);
  r.number("damping_per_second", solver.dampingPerSecond, 0.0, 1e3);
  r.number("teleport_distance", solver.teleportMeters, 0.0, 1e6, true);
  r.boolean("guards", solver.guards);
  r.vec3("gravity", solver.gravity);
  if (std::string error = r.ok() ? substepGuardError(solver) : ""; !error.empty()) r.fail("max_substep", error);
}

void readAnimation(Reader& r, HeadMotion& motion) {
  int kind = r.choice("type", {"none", "swing", "keyframes"});
  if (kind >= 0) motion.kind = AnimationKind(kind);
  r.number("yaw_amplitude_degrees", motion.yawAmplitudeDegrees, 0.0, 180.0);
  r.number("sway_amplitude", motion.swayAmplitudeMeters, 0.0, 100.0);
  r.number("frequency", motion.frequencyHz, 0.0, 100.0);
  r.vec3("offset", motion.offset, -1e7, 1e7);
  r.boolean("loop", motion.loop);
  if (r.has("keyframes")) motion.keyframes.clear();
  r.array("keyframes", 4096, [&](Reader& k, size_t i) {
    Keyframe key;
    k.number("time", key.timeSeconds, 0.0, 1e6);
    k.vec3("translate", key.translate);
    k.vec3("rotate_degrees", key.rotateDegrees);
    if (k.ok() && i > 0 && key.timeSeconds <= motion.keyframes.back().timeSeconds)
      k.fail("time", "must be later than the previous keyframe's");
    motion.keyframes.push_back(key);
  });
  if (r.ok() && motion.kind == AnimationKind::Keyframes && motion.keyframes.empty())
    r.fail("keyframes", "needs at least one keyframe when animation.type is \"keyframes\"");
}

void readMaterial(Reader& r, MaterialSettings& m) {
  r.number("diffuse_scale", m.diffuseScale, -100.0, 100.0);
  r.number("diffuse_bias", m.diffuseBias, -100.0, 100.0);
  r.vec3("diffuse_color", m.diffuseColor, 0.0, 100.0);
  r.vec3("specular1_color", m.specularColor1, 0.0, 100.0);
  r.number("shininess1", m.shininess1, 0.0, 10000.0);
  r.boolean("secondary_lobe", m.secondaryLobe);
  r.vec3("specular2_color", m.specularColor2, 0.0, 100.0);
  r.number("shininess2", m.shininess2, 0.0, 10000.0);
  r.number("primary_shift", m.primaryShift, -1.0, 1.0);
  r.number("secondary_shift", m.secondaryShift, -1.0, 1.0);
  r.number("shift_jitter", m.shiftJitter, 0.0, 1.0);
  r.count("texture_seed", m.textureSeed, 0, 0xFFFFFFFFu);
  r.number("texture_repeat", m.textureRepeat, 0.0, 1000.0, true);
  r.vec3("base_color", m.baseColor, 0.0, 1.0);
  r.number("root_width", m.rootWidthMeters, 0.0, 1.0, true);
  r.number("tip_width", m.tipWidthMeters, 0.0, 1.0);
}

void readScene(Reader& r, Scene& scene) {
  r.object("strands", [&](Reader& s) { readStrands(s, scene.strands); });
  r.object("head", [&](Reader& h) { readHead(h, scene.head); });
  if (r.has("colliders")) scene.colliders.clear(); // an empty list means no collider at all
  r.array("colliders", gpu::kMaxColliders, [&](Reader& c, size_t) {
    SphereCollider collider;
    c.vec3("centre", collider.centre);
    c.number("radius", collider.radiusMeters, 0.0, 1e3, true);
    scene.colliders.push_back(collider);
  });
  r.object("solver", [&](Reader& s) { readSolver(s, scene.solver); });
  r.object("animation", [&](Reader& a) { readAnimation(a, scene.motion); });
  r.object("light", [&](Reader& l) {
    l.vec3("direction", scene.light.direction, -1e4, 1e4, true);
    l.vec3("color", scene.light.color, 0.0, 100.0);
    l.number("intensity", scene.light.intensity, 0.0, 1000.0);
    l.number("ambient", scene.light.ambient, 0.0, 100.0);
  });
  r.object("material", [&](Reader& m) { readMaterial(m, scene.material); });
  r.object("camera", [&](Reader& c) {
    c.vec3("eye", scene.camera.eye);
    c.vec3("target", scene.camera.target);
    c.number("fov_degrees", scene.camera.fovYDegrees, 0.0, 179.0, true);
    c.number("near", scene.camera.nearMeters, 0.0, 1e3, true);
    c.number("far", scene.camera.farMeters, 0.0, 1e7, true);
    if (c.ok() && scene.camera.farMeters <= scene.camera.nearMeters) c.fail("far", "must be greater than camera.near");
    if (c.ok() && !(glm::length(scene.camera.target - scene.camera.eye) > 0.0)) // the view direction is normalized
      c.fail("target", "must differ from camera.eye, by more than rounds to 0");
  });
  r.object("output", [&](Reader& o) {
    o.count("width", scene.width, 16, 16384);
    o.count("height", scene.height, 16, 16384);
    o.count("msaa", scene.msaa, 1, 8);
    if (o.ok() && (scene.msaa & (scene.msaa - 1)) != 0) o.fail("msaa", "must be 1, 2, 4 or 8 (got " + std::to_string(scene.msaa) + ")");
    int expansion = o.choice("expansion", expansionNames());
    if (expansion >= 0) scene.expansion = Expansion(expansion);
  });
  r.finish();
}

json vec(const glm::dvec3& v) {
  return json::array({v.x, v.y, v.z});
}

json transformJson(const Transform& t) {
  return {{"scale", t.scale}, {"rotate_degrees", vec(t.rotateDegrees)}, {"translate", vec(t.translate)}};
}

json strandsJson(const StrandSettings& s) {
  const char* sources[] = {"cap", "mesh", "file"};
  json j = {{"source", sources[int(s.source)]},
            {"count", s.count},
            {"particles", s.particlesPerStrand},
            {"length", s.lengthMeters},
            {"region_axis", vec(s.regionAxis)},
            {"region_angle_degrees", s.regionAngleDegrees},
            {"seed", s.seed},
            {"pinned", s.pinned},
            {"transform", transformJson(s.transform)}};
  if (s.source == StrandSource::File) j["file"] = s.file;
  return j;
}

json materialJson(const MaterialSettings& m) {
  return {{"diffuse_scale", m.diffuseScale},
          {"diffuse_bias", m.diffuseBias},
          {"diffuse_color", vec(m.diffuseColor)},
          {"specular1_color", vec(m.specularColor1)},
          {"shininess1", m.shininess1},
          {"secondary_lobe", m.secondaryLobe},
          {"specular2_color", vec(m.specularColor2)},
          {"shininess2", m.shininess2},
          {"primary_shift", m.primaryShift},
          {"secondary_shift", m.secondaryShift},
          {"shift_jitter", m.shiftJitter},
          {"texture_seed", m.textureSeed},
          {"texture_repeat", m.textureRepeat},
          {"base_color", vec(m.baseColor)},
          {"root_width", m.rootWidthMeters},
          {"tip_width", m.tipWidthMeters}};
}


json solverJson(const Solver& s) {
  return {{"simulate", s.simulate}, {"method", solverNames()[size_t(s.method)]}, {"dt", s.frameSeconds},
          {"substeps", s.substeps}, {"max_substep", s.maxSubstepSeconds}, {"damping", s.damping},
          {"iterations", s.iterations}, {"relaxation", s.relaxation}, {"stretch_compliance", s.stretchCompliance},
          {"bending", s.bending}, {"bend_compliance", s.bendCompliance}, {"damping_per_second", s.dampingPerSecond},
          {"teleport_distance", s.teleportMeters}, {"guards", s.guards}, {"gravity", vec(s.gravity)}};
}

json animationJson(const HeadMotion& a) {
  const char* kinds[] = {"none", "swing", "keyframes"};
  json keys = json::array();
  for (const Keyframe& k : a.keyframes)
    keys.push_back(
        {{"time", k.timeSeconds}, {"translate", vec(k.translate)}, {"rotate_degrees", vec(k.rotateDegrees)}});
  return {{"type", kinds[int(a.kind)]},
          {"yaw_amplitude_degrees", a.yawAmplitudeDegrees},
          {"sway_amplitude", a.swayAmplitudeMeters},
          {"frequency", a.frequencyHz},
          {"loop", a.loop},
          {"keyframes", keys}};
}

// No scene field nests deeper than animation.keyframes[i].translate, five arrays and objects from
// the top; past this a file is refused while it is parsed, so that nothing later (quoting a value in
// an error, or destroying it) walks a value nested thousands deep.
constexpr size_t kMaxNesting = 32;

// An array or object the parser is inside, and the element or field of it being read.
struct OpenValue {
  bool object = false;
  std::string key;  // an object's field being read
  size_t index = 0; // an array's element being read
  std::set<std::string> keys; // an object's fields so far: nlohmann keeps the last of two, silently
};

// What the parse callback follows: how far into the text the parser has read and where in the
// document it is, so that what it refuses can name a field, a line and a column.
struct ParseState {
  const std::string& text;
  const char* reached; // one past the last character the parser has read
  std::vector<OpenValue> open;
};

// An input iterator over the text that records in ParseState::reached how far the parser has
// read: nlohmann's parse callback is not told where in the text it is.
struct TrackedChars {
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  const char* at;
  const char** reached;

  reference operator*() const { return *at; }
  TrackedChars& operator++() {
    *reached = ++at;
    return *this;
  }
  bool operator==(const TrackedChars& other) const { return at == other.at; }
  bool operator!=(const TrackedChars& other) const { return at != other.at; }
};

// Thrown from the parse callback to stop parsing; the message does not name the file.
struct Refused {
  std::string message;
};

// "line 3, column 14" for the character at `offset`, counted as nlohmann's own messages count
// (lines from 1, columns in bytes from 1).
std::string textPosition(const std::string& text, size_t offset) {
  size_t line = 1 + size_t(std::count(text.begin(), text.begin() + offset, '\n'));
  size_t newline = offset == 0 ? std::string::npos : text.rfind('\n', offset - 1);
  size_t column = offset - (newline == std::string::npos ? 0 : newline + 1) + 1;
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// Where the string that ends at `closingQuote` starts: the last quote before it that no backslash
// escapes (inside a string, backslashes come in escapes, so an even run of them escapes nothing).
size_t stringStart(const std::string& text, size_t closingQuote) {
  for (size_t at = closingQuote; at-- > 0;) {
    if (text[at] != '"') continue;
    size_t backslashes = 0;
    while (backslashes < at && text[at - 1 - backslashes] == '\\')
      ++backslashes;
    if (backslashes % 2 == 0) return at;
  }
  return 0;
}

// The path of the value being read, as the Reader names fields ("colliders[0].centre[1]"); with
// `toField`, only as far as its last field name ("colliders[0].centre").
std::string openPath(const std::vector<OpenValue>& open, bool toField = false) {
  std::string path;
  size_t fieldEnd = 0;
  for (const OpenValue& value : open) {
    if (value.object) {
      if (!path.empty()) path += '.';
      path += value.key;
      fieldEnd = path.size();
    } else {
      path += '[';
      path += std::to_string(value.index);
      path += ']';
    }
  }
  return toField ? path.substr(0, fieldEnd) : path;
}

// A value ended: the array it is in moves on to its next element.
void nextElement(ParseState& state) {
  if (!state.open.empty() && !state.open.back().object) ++state.open.back().index;
}

// The parse callback: it follows where in the document the parser is, and stops it (throwing
// Refused) where the document nests too deep or repeats a field.
bool onParseEvent(ParseState& state, json::parse_event_t event, const json& parsed) {
  size_t reached = size_t(state.reached - state.text.data());
  switch (event) {
  case json::parse_event_t::object_start:
  case json::parse_event_t::array_start:
    if (state.open.size() >= kMaxNesting) {
      std::string field = openPath(state.open, true);
      throw Refused{(field.empty() ? "" : field + ": ") + "arrays and objects nest more than " +
                    std::to_string(kMaxNesting) + " levels deep at " + textPosition(state.text, reached - 1)};
    }
    state.open.push_back({event == json::parse_event_t::object_start});
    break;
  case json::parse_event_t::key: {
    OpenValue& object = state.open.back();
    object.key = parsed.get<std::string>();
    // The key's closing quote is the last character read.
    if (!object.keys.insert(object.key).second)
      throw Refused{openPath(state.open) + ": is given twice, the second time at " +
                    textPosition(state.text, stringStart(state.text, reached - 1))};
    break;
  }
  case json::parse_event_t::object_end:
  case json::parse_event_t::array_end:
    state.open.pop_back();
    nextElement(state);
    break;
  case json::parse_event_t::value: nextElement(state); break;
  }
  return true;
}

// The error for a number too large for a double, which nlohmann reports with no position: the
// number ("number overflow parsing '1e999'") is found where the parser stopped, one character past
// it unless the text ends there (a number ends in a digit, what follows it does not).
std::string overflowError(const ParseState& state, const std::string& what) {
  size_t quote = what.find('\'');
  std::string number = quote == std::string::npos ? "" : what.substr(quote + 1, what.rfind('\'') - quote - 1);
  size_t end = size_t(state.reached - state.text.data());
  if (end > 0 && !std::isdigit(uint8_t(state.text[end - 1]))) --end;
  if (number.empty() || number.size() > end || state.text.compare(end - number.size(), number.size(), number) != 0)
    return "not valid JSON: " + what; // not where it should be: say what nlohmann said
  std::string field = openPath(state.open);
  std::ostringstream message;
  message << (field.empty() ? "" : field + ": ") << number << " at " << textPosition(state.text, end - number.size())
          << " is too large for a 64-bit float (largest " << std::setprecision(2) << std::numeric_limits<double>::max()
          << ")";
  return message.str();
}

// Parses `text` as JSON, refusing what the scene format cannot mean; the error does not name the file.
bool parseJson(const std::string& text, json& document, std::string& error) {
  ParseState state{text, text.data(), {}};
  TrackedChars begin{text.data(), &state.reached}, end{text.data() + text.size(), &state.reached};
  try {
    document = json::parse(begin, end, [&state](int, json::parse_event_t event, json& parsed) {
      return onParseEvent(state, event, parsed);
    });
  } catch (const Refused& refused) {
    error = refused.message;
    return false;
  } catch (const json::parse_error& e) {
    // nlohmann says "[json.exception.parse_error.101] parse error at line 1, column 25: why".
    std::string what = e.what();
    size_t at = what.find("at line ");
    error = "not valid JSON " +
            (at == std::string::npos ? "at byte " + std::to_string(e.byte) + ": " + what : what.substr(at));
    return false;
  } catch (const json::exception& e) {
    std::string what = e.what();
    size_t end = what.find("] ");
    what = end == std::string::npos ? what : what.substr(end + 2);
    error = e.id == 406 ? overflowError(state, what) : "not valid JSON: " + what;
    return false;
  }
  return true;
}

} // namespace

json sceneToJson(const Scene& scene) {
  const char* shapes[] = {"sphere", "mesh", "none"};
  json head = {{"shape", shapes[int(scene.head.shape)]},
               {"radius", scene.head.radiusMeters},
               {"transform", transformJson(scene.head.transform)},
               {"color", vec(scene.head.color)}};
  if (scene.head.shape == HeadShape::Mesh) head["mesh"] = scene.head.mesh;
  json colliders = json::array();
  for (const SphereCollider& c : scene.colliders)
    colliders.push_back({{"centre", vec(c.centre)}, {"radius", c.radiusMeters}});
  const Light& light = scene.light;
  const Camera& camera = scene.camera;
  return {{"strands", strandsJson(scene.strands)},
          {"head", head},
          {"colliders", colliders},
          {"solver", solverJson(scene.solver)},
          {"animation", animationJson(scene.motion)},
          {"light",
           {{"direction", vec(light.direction)},
            {"color", vec(light.color)},
            {"intensity", light.intensity},
            {"ambient", light.ambient}}},
          {"material", materialJson(scene.material)},
          {"camera",
           {{"eye", vec(camera.eye)},
            {"target", vec(camera.target)},
            {"fov_degrees", camera.fovYDegrees},
            {"near", camera.nearMeters},
            {"far", camera.farMeters}}},
          {"output", {{"width", scene.width}, {"height", scene.height}, {"expansion", expansionName(scene.expansion)},
                      {"msaa", scene.msaa}}}};
}

bool parseScene(const std::string& text, const std::string& name, const std::string& directory, Scene& scene,
                std::string& error) {
  json document;
  if (!parseJson(text, document, error)) {
    error = name + ": " + error;
    return false;
  }
  if (!document.is_object()) {
    error = name + ": must be a JSON object (got " + shortText(document) + ")";
    return false;
  }
  Scene result = defaultScene();
  result.directory = directory;
  result.file = name;
  std::string fieldError;
  Reader reader(document, "", fieldError);
  readScene(reader, result);
  if (!fieldError.empty()) {
    error = name + ": " + fieldError;
    return false;
  }
  scene = result;
  return true;
}

bool loadScene(const std::string& path, Scene& scene, std::string& error) {
  if (std::string why = whyNotAFileToRead(path); !why.empty()) {
    error = path + ": cannot read the scene file: " + why;
    return false;
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    error = path + ": cannot open the scene file";
    return false;
  }
  std::stringstream text;
  text << file.rdbuf();
  size_t slash = path.find_last_of('/');
  std::string directory = slash == std::string::npos ? "." : path.substr(0, slash);
  return parseScene(text.str(), path, directory, scene, error);
}

const std::vector<const char*>& expansionNames() {
  static const std::vector<const char*> names = {"auto", "geometry", "vertex", "compute"};
  return names;
}

const char* expansionName(Expansion expansion) { return expansionNames()[size_t(expansion)]; }

const std::vector<const char*>& solverNames() {
  static const std::vector<const char*> names = {"dftl", "ftl", "pbd_gauss_seidel", "pbd_jacobi", "xpbd"};
  return names;
}

} // namespace hair
