#pragma once
// Strict reading of one JSON object: typed getters that name the field path
// in their errors, and a final check that refuses keys nobody asked for.
//
// A Fields given a record writes into it every value a getter returns, the
// defaults included, so that what was read and what is recorded are one act
// (the effective scene, core/scene/scene.h, is this record). Record::as_written
// copies a present value as the file wrote it (1 stays 1, not 1.0: the
// record feeds cache keys, which must not change with this code) and a
// default as its C++ type; Record::as_read records the returned value typed,
// present or not. An absent string whose default is "" is not recorded (""
// means "no value": name, description).
#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "core/util/math.h"

namespace bs {

enum class Record { as_written, as_read };

class Fields {
 public:
  Fields(const nlohmann::json& j, std::string source, std::string path, nlohmann::json* record = nullptr,
         Record mode = Record::as_written);
  // Also records key as allowed here, for finish()'s list of allowed fields.
  bool has(const std::string& key) const {
    known_.insert(key);
    return j_.contains(key);
  }
  double number(const std::string& key) const;
  double number(const std::string& key, double fallback) const;
  long long integer(const std::string& key, long long lo, long long hi) const;
  long long integer(const std::string& key, long long lo, long long hi, long long fallback) const;
  bool boolean(const std::string& key, bool fallback) const;
  std::string string(const std::string& key) const;
  std::string string(const std::string& key, const std::string& fallback) const;
  std::string choice(const std::string& key, const std::vector<std::string>& allowed, const std::string& fallback) const;
  Vec3 vec3(const std::string& key) const;
  Vec3 vec3(const std::string& key, const Vec3& fallback) const;
  std::vector<double> numbers(const std::string& key) const;
  Fields object(const std::string& key) const;
  // The object at key, or an empty one when key is absent (every field then
  // takes its default, and the record gets the block with them).
  Fields object_or_empty(const std::string& key, Record mode) const;
  // Element i of the array at key (array(key) first), recorded at key.i.
  Fields item(const std::string& key, size_t i) const;
  // An array; recorded as written when its elements are not read by item().
  const nlohmann::json& array(const std::string& key) const;
  // Records a value other than the one read (e.g. a path made absolute).
  void record_as(const std::string& key, nlohmann::json value) const;
  const nlohmann::json& raw(const std::string& key) const;
  // Refuses every key not read so far (call after reading all fields).
  void finish() const;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::string path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  const std::string& source() const { return source_; }

 private:
  const nlohmann::json& get(const std::string& key) const;
  // Records key: as_written and present: the file's value; else the value read.
  void note(const std::string& key, nlohmann::json value) const;
  const nlohmann::json& j_;
  nlohmann::json* record_;
  Record mode_;
  std::string source_, path_;
  mutable std::set<std::string> used_;
  mutable std::set<std::string> known_;  // asked about with has(): allowed even if absent
};

// Range checks that produce the one-line message format.
void require_range(const Fields& f, const std::string& key, double v, double lo, double hi, bool lo_open = false,
                   bool hi_open = false);

}  // namespace bs
