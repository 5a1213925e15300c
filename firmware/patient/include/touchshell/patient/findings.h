#pragma once
// The patient's mode and findings. Normal, or neurological (a stroke), whose findings follow
// the NIH Stroke Scale items and are set one by one. Pure: findings in, the face's resting
// blendshapes and each side's strength out.

#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/render/head_content.h"

namespace touchshell::patient {

enum class Mode { normal, neurological };
enum class Side { left, right };  // the patient's own
// A central palsy (a stroke) spares the forehead below grade 3; a peripheral one (Bell's
// palsy, the classic mimic) takes the whole side: forehead, and the eye does not close.
enum class Palsy { central, peripheral };
// A pupil's size at rest and how it reacts to light (direct and consensual).
enum class PupilSize { small, normal, dilated };
enum class PupilReaction { brisk, sluggish, fixed };
struct Pupil {
  PupilSize size = PupilSize::normal;
  PupilReaction reaction = PupilReaction::brisk;
  bool operator==(const Pupil&) const = default;
};
const char* to_string(Mode mode);
const char* to_string(Side side);
const char* to_string(Palsy palsy);

struct Findings {
  Mode mode = Mode::normal;  // normal: every finding below is ignored
  Side affected = Side::left;
  int consciousness = 0;  // NIHSS 1a: 0 alert, 1 drowsy (slow answers), 2 obtunded (answers only to repeated touch), 3 unresponsive
  int questions = 0;      // NIHSS 1b: 0 month and age answered right, 1 one right, 2 neither
  int commands = 0;       // NIHSS 1c: 0 obeys the eye command and the other, 1 the eye command only, 2 neither
  int best_gaze = 0;      // NIHSS 2: 0 normal, 1 partial gaze palsy, 2 forced deviation
  std::optional<Side> gaze_to;  // where a gaze palsy turns the eyes; empty: toward the lesion, away from the weak side
  int visual_fields = 0;  // NIHSS 3: 0 none, 1 partial hemianopia, 2 complete hemianopia (on the affected side), 3 bilateral
  int facial_palsy = 0;   // NIHSS 4: 0 normal, 1 minor, 2 partial (the lower face), 3 complete (upper and lower)
  Palsy palsy = Palsy::central;
  int sensory = 0;        // NIHSS 8: 0 normal, 1 mild to moderate loss, 2 severe or total
  int language = 0;       // NIHSS 9: 0 normal, 1 mild to moderate aphasia, 2 severe, 3 mute or global
  int dysarthria = 0;     // NIHSS 10: 0 normal, 1 mild to moderate, 2 severe
  int extinction = 0;     // NIHSS 11: 0 normal, 1 extinction (the affected side's touch is lost under double stimulation), 2 profound hemi-inattention (that side ignored)
  bool ptosis = false;    // the upper lid droops on the affected side
  bool tongue_deviation = false;  // the tongue, put out, points to the affected side (a central lesion)
  Pupil pupil_left, pupil_right;  // the patient's own eyes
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
// the lid droops (ptosis), both lids fall as consciousness falls. A central palsy (1 or 2)
// spares the forehead; a complete one (3) and a peripheral one from 2 lower the brow too,
// and a peripheral one widens the eye (the lid's muscle is weak).
render::MorphWeights resting_weights(const Findings& findings);

// How much the muscles of one side can still move, 0 to 1: the lower face (smile, mouth
// corner) and the upper face (brow, forehead, the eye's closing). A peripheral palsy weakens
// both alike.
struct SideStrength {
  double lower = 1, upper = 1;
};
SideStrength strength(const Findings& findings, Side side);

// The mouth's shapes while speaking, each side's ("..._L", "..._R") scaled by that side's
// lower-face strength, so that the weak corner moves less; the jaw and the shapes of no side
// are kept. Pure.
render::MorphWeights mouth_by_strength(const render::MorphWeights& mouth, const Findings& findings);

// Whether the findings fit one lesion, for the instructor (nothing is refused): the lesion
// they imply ("right hemisphere", "left hemisphere", "the left facial nerve (peripheral)",
// or empty with nothing lateralised) and a warning for each combination that does not fit
// it, in words. Pure.
struct Consistency {
  std::string lesion;
  std::vector<std::string> warnings;
};
Consistency check_consistency(const Findings& findings);
nlohmann::json to_json(const Consistency& consistency);

}  // namespace touchshell::patient
