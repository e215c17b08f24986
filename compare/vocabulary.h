#pragma once
// compare's typed vocabularies, each with its one spelling in JSON (plan
// files, sweep files and results keep these strings).
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/scene/json_fields.h"

namespace bs::cmp {

// A job's role: the reference of its configuration and kind, or a method under test.
enum class JobRole { Reference, Method };
const char* to_string(JobRole r);                           // "reference" | "method"
std::optional<JobRole> job_role_from(const std::string& s);  // nullopt for anything else

// Output kinds (methods.h): "image" (channel "medium") or "psi" (channel "psi").
enum class OutputKind { Image, Psi };
const char* to_string(OutputKind k);
std::optional<OutputKind> output_kind_from(const std::string& s);
// An entry of a sweep's "kinds" list at `field` of f; anything else fails f.
OutputKind parse_kind(const Fields& f, const char* field, const nlohmann::json& k);  // throws InputError

// JSON as the strings above; reading anything else throws json::other_error.
void to_json(nlohmann::json& j, JobRole r);
void from_json(const nlohmann::json& j, JobRole& r);
void to_json(nlohmann::json& j, OutputKind k);
void from_json(const nlohmann::json& j, OutputKind& k);

}  // namespace bs::cmp
