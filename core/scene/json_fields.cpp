#include "core/scene/json_fields.h"

namespace bs {

using nlohmann::json;

static std::string type_name(const json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "a boolean";
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  return "an object";
}

Fields::Fields(const json& j, std::string source, std::string path, json* record, Record mode)
    : j_(j), record_(record), mode_(mode), source_(std::move(source)), path_(std::move(path)) {
  if (!j_.is_object())
    throw InputError(fmt::format("{}: {}: expected an object, got {}", source_, path_.empty() ? "<top>" : path_,
                                 type_name(j_)));
  if (record_ && !record_->is_object()) *record_ = json::object();
}

void Fields::note(const std::string& key, json value) const {
  if (!record_) return;
  const auto it = j_.find(key);
  (*record_)[key] = mode_ == Record::as_written && it != j_.end() ? *it : std::move(value);
}

void Fields::record_as(const std::string& key, json value) const {
  if (record_) (*record_)[key] = std::move(value);
}

void Fields::fail(const std::string& key, const std::string& what) const {
  throw InputError(fmt::format("{}: {}: {}", source_, path(key), what));
}

const json& Fields::get(const std::string& key) const {
  used_.insert(key);
  if (!j_.contains(key)) fail(key, "required field is missing");
  return j_.at(key);
}

const json& Fields::raw(const std::string& key) const {
  const json& v = get(key);
  note(key, v);
  return v;
}

double Fields::number(const std::string& key) const {
  const json& v = get(key);
  if (!v.is_number()) fail(key, "expected a number, got " + type_name(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(key, "must be finite");
  note(key, d);
  return d;
}
double Fields::number(const std::string& key, double fallback) const {
  used_.insert(key);
  if (has(key)) return number(key);
  note(key, fallback);
  return fallback;
}

long long Fields::integer(const std::string& key, long long lo, long long hi) const {
  const json& v = get(key);
  if (!v.is_number()) fail(key, "expected an integer, got " + type_name(v));
  const double d = v.get<double>();
  if (d != std::floor(d)) fail(key, fmt::format("expected an integer, got {}", d));
  if (d < static_cast<double>(lo) || d > static_cast<double>(hi))
    fail(key, fmt::format("must be in [{}, {}], got {}", lo, hi, d));
  note(key, static_cast<long long>(d));
  return static_cast<long long>(d);
}
long long Fields::integer(const std::string& key, long long lo, long long hi, long long fallback) const {
  used_.insert(key);
  if (has(key)) return integer(key, lo, hi);
  note(key, fallback);
  return fallback;
}

bool Fields::boolean(const std::string& key, bool fallback) const {
  used_.insert(key);
  bool b = fallback;
  if (has(key)) {
    const json& v = get(key);
    if (!v.is_boolean()) fail(key, "expected true or false, got " + type_name(v));
    b = v.get<bool>();
  }
  note(key, b);
  return b;
}

std::string Fields::string(const std::string& key) const {
  const json& v = get(key);
  if (!v.is_string()) fail(key, "expected a string, got " + type_name(v));
  std::string s = v.get<std::string>();
  // Names, paths and commands end up in file names, logs and job scripts: a
  // newline there is an injection (a Slurm script's comment line), never a
  // name. Only free text ("description") may break lines.
  const bool text = key == "description";
  for (unsigned char c : s)
    if ((c < 0x20 && !(text && (c == '\n' || c == '\t'))) || c == 0x7f)
      fail(key, fmt::format("contains a control character (code {}); names, paths and commands may not", int(c)));
  note(key, s);
  return s;
}
std::string Fields::string(const std::string& key, const std::string& fallback) const {
  used_.insert(key);
  if (has(key)) return string(key);
  if (!fallback.empty()) note(key, fallback);
  return fallback;
}

std::string Fields::choice(const std::string& key, const std::vector<std::string>& allowed,
                           const std::string& fallback) const {
  const std::string s = fallback.empty() ? string(key) : string(key, fallback);
  for (const auto& a : allowed)
    if (a == s) return s;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  fail(key, fmt::format("'{}' is not one of: {}", s, list));
}

std::vector<double> Fields::numbers(const std::string& key) const {
  const json& v = get(key);
  if (!v.is_array()) fail(key, "expected an array of numbers, got " + type_name(v));
  std::vector<double> out;
  for (const auto& x : v) {
    if (!x.is_number()) fail(key, "expected an array of numbers, found " + type_name(x));
    const double d = x.get<double>();
    if (!std::isfinite(d)) fail(key, "entries must be finite");
    out.push_back(d);
  }
  note(key, out);
  return out;
}

Vec3 Fields::vec3(const std::string& key) const {
  const auto v = numbers(key);
  if (v.size() != 3) fail(key, fmt::format("expected 3 numbers, got {}", v.size()));
  // Scene coordinates beyond 1e9 lengths leave no precision for the
  // 1e-6-sized beams and pixels the methods resolve.
  for (double x : v)
    if (std::abs(x) > 1e9) fail(key, fmt::format("components must be within [-1e9, 1e9], got {}", x));
  return {v[0], v[1], v[2]};
}
Vec3 Fields::vec3(const std::string& key, const Vec3& fallback) const {
  used_.insert(key);
  if (has(key)) return vec3(key);
  note(key, std::vector<double>{fallback.x, fallback.y, fallback.z});
  return fallback;
}

Fields Fields::object(const std::string& key) const {
  const json& v = get(key);
  return Fields(v, source_, path(key), record_ ? &(*record_)[key] : nullptr, mode_);
}

Fields Fields::object_or_empty(const std::string& key, Record mode) const {
  static const json empty = json::object();
  used_.insert(key);
  return Fields(has(key) ? get(key) : empty, source_, path(key), record_ ? &(*record_)[key] : nullptr, mode);
}

Fields Fields::item(const std::string& key, size_t i) const {
  const json& a = array(key);
  if (record_) (*record_)[key][i] = json::object();
  return Fields(a.at(i), source_, fmt::format("{}.{}", path(key), i), record_ ? &(*record_)[key][i] : nullptr, mode_);
}

const json& Fields::array(const std::string& key) const {
  const json& v = get(key);
  if (!v.is_array()) fail(key, "expected an array, got " + type_name(v));
  if (record_ && !record_->contains(key)) (*record_)[key] = v;
  return v;
}

void Fields::finish() const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (used_.count(it.key())) continue;
    std::set<std::string> allowed = used_;
    allowed.insert(known_.begin(), known_.end());
    std::string known;
    for (const auto& k : allowed) known += (known.empty() ? "" : ", ") + k;
    fail(it.key(), fmt::format("unknown field (allowed here: {})", known));
  }
}

void require_range(const Fields& f, const std::string& key, double v, double lo, double hi, bool lo_open,
                   bool hi_open) {
  const bool ok = (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  if (!ok)
    f.fail(key, fmt::format("must be in {}{}, {}{}, got {}", lo_open ? "(" : "[", lo, hi, hi_open ? ")" : "]", v));
}

}  // namespace bs
