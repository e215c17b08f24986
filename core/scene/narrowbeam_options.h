#pragma once
// The narrow-beam methods' choices (narrowbeam/) as enums, each with ONE
// table of the names a scene file writes for it. The scene parser
// (scene.cpp), the effective scene, the tools' option checks and every
// output's metadata all take their strings from these tables.
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace bs {

// The second moment M2(z) of the scattered flux (narrowbeam/theory/beam_params.h).
enum class M2Variant { Paper, FermiEyges };  // Eq. 24 as corrected | Fermi-Eyges
// The reading of Eqs. 30-33 for the multiply scattered phase function (narrowbeam/render/ms_phase.h).
enum class MsReading { Transport, Literal };
// Nodes along a view ray for the proposed renderer (narrowbeam/render/march.h).
enum class MarchScheme { Uniform, Adaptive };  // the paper's equal steps | adaptive

// In the order error messages list the choices.
inline constexpr std::array<std::pair<M2Variant, std::string_view>, 2> kM2VariantNames{
    {{M2Variant::Paper, "paper"}, {M2Variant::FermiEyges, "fermi-eyges"}}};
inline constexpr std::array<std::pair<MsReading, std::string_view>, 2> kMsReadingNames{
    {{MsReading::Transport, "transport"}, {MsReading::Literal, "literal"}}};
inline constexpr std::array<std::pair<MarchScheme, std::string_view>, 2> kMarchSchemeNames{
    {{MarchScheme::Uniform, "uniform"}, {MarchScheme::Adaptive, "adaptive"}}};

// names_of(E{}) picks the table of E; the templates below work for any E that has one.
constexpr const auto& names_of(M2Variant) { return kM2VariantNames; }
constexpr const auto& names_of(MsReading) { return kMsReadingNames; }
constexpr const auto& names_of(MarchScheme) { return kMarchSchemeNames; }

template <class E>
concept NamedEnum = requires(E e) { names_of(e); };

template <NamedEnum E>
std::string to_string(E v) {
  for (const auto& [e, name] : names_of(v))
    if (e == v) return std::string(name);
  return "?";  // unreachable: every enumerator is in its table
}

template <NamedEnum E>
std::optional<E> from_string(std::string_view s) {
  for (const auto& [e, name] : names_of(E{}))
    if (name == s) return e;
  return std::nullopt;
}

template <NamedEnum E>
std::vector<std::string> choice_names() {
  std::vector<std::string> out;
  for (const auto& entry : names_of(E{})) out.emplace_back(entry.second);
  return out;
}

}  // namespace bs
