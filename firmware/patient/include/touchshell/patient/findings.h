#pragma once
// The patient's mode and findings. Normal, or neurological (a stroke), whose findings follow
// the NIH Stroke Scale items and are set one by one. Pure: findings in, the face's resting
// blendshapes and each side's strength out.

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "touchshell/core/result.h"
#include "touchshell/render/head_content.h"

namespace touchshell::patient {

enum class Mode { normal, neurological };
enum class Side { left, right };  // the patient's own
const char* to_string(Mode mode);
const char* to_string(Side side);

struct Findings {
  Mode mode = Mode::normal;  // normal: every finding below is ignored
  Side affected = Side::left;
  int facial_palsy = 0;  // NIHSS 4: 0 normal, 1 minor, 2 partial (the lower face), 3 complete (upper and lower)
  int sensory = 0;       // NIHSS 8: 0 normal, 1 mild to moderate loss, 2 severe or total
  int dysarthria = 0;    // NIHSS 10: 0 normal, 1 mild to moderate, 2 severe
  int best_gaze = 0;     // NIHSS 2: 0 normal, 1 partial gaze palsy, 2 forced deviation
  int extinction = 0;    // NIHSS 11: 0 normal, 1 extinction (the affected side's touch is lost under double stimulation), 2 profound hemi-inattention (that side ignored)
  bool ptosis = false;   // the upper lid droops on the affected side
  bool operator==(const Findings&) const = default;
};

// Each item within its range; the error names the item and its range.
Status validate_findings(const Findings& findings);

// The findings that act: all zero in normal mode.
Findings effective(const Findings& findings);

// From the API's JSON ({"mode": "neurological", "affected": "left", "facial_palsy": 2, ...});
// keys left out keep `base`'s values; an unknown key, a wrong type or a value out of range
// is an error that names the key. `key_at_fault`, if given, gets that key for an API
// reply's "field" (empty when the request as a whole is wrong).
Result<Findings> findings_from_json(const nlohmann::json& j, const Findings& base = {}, std::string* key_at_fault = nullptr);
nlohmann::json to_json(const Findings& findings);

// The face at rest with these findings: the lower face droops on the affected side
// (facial palsy), the eyes deviate toward the lesion, away from the weak side (best gaze),
// the lid droops (ptosis). A central palsy (1 or 2) spares the forehead; a complete one
// (3) lowers the brow too.
render::MorphWeights resting_weights(const Findings& findings);

// How much the muscles of one side can still move, 0 to 1: the lower face (smile, mouth
// corner) and the upper face (brow, forehead).
struct SideStrength {
  double lower = 1, upper = 1;
};
SideStrength strength(const Findings& findings, Side side);

// The mouth's shapes while speaking, each side's ("..._L", "..._R") scaled by that side's
// lower-face strength, so that the weak corner moves less; the jaw and the shapes of no side
// are kept. Pure.
render::MorphWeights mouth_by_strength(const render::MorphWeights& mouth, const Findings& findings);

}  // namespace touchshell::patient
