#pragma once
// The stroke exam's commands and what the findings make of them, and the patient's language.
// Pure: a command and the findings in, whether the patient obeys and the face it makes out;
// a line, the aphasia grade and a seed in, the line as the patient says it out.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "touchshell/patient/findings.h"
#include "touchshell/render/head_content.h"

namespace touchshell::patient {

// What the examiner asks. The face commands are answered with the face; the finger counts
// (the visual fields, NIHSS 3: fingers held up on the patient's left or right) with words.
enum class ExamCommand {
  close_eyes_tightly,
  show_teeth,
  puff_cheeks,
  raise_eyebrows,
  stick_out_tongue,
  fingers_left,
  fingers_right,
  pen_light_left,  // a pen light in the patient's left eye: that pupil (direct) and the other (consensual) react
  pen_light_right,
};
struct ExamCommandInfo {
  ExamCommand command;
  const char* id;     // "show_teeth": the API's name
  const char* words;  // "Show me your teeth.": what the examiner says
  double hold_s;      // how long the face holds it
};
const std::vector<ExamCommandInfo>& exam_commands();
const ExamCommandInfo& info(ExamCommand command);
std::optional<ExamCommand> exam_command_from_id(const std::string& id);

// Whether the patient obeys, and if not why ("unresponsive", "unroused", "not_understood").
// A pen light is a reflex: never refused.
// NIHSS 1c: at 1 the patient does the eye command only (the scale's other command is the
// hand's, which the head cannot show), at 2 none; obtunded or worse (1a >= 2), none; a
// global aphasia (9 = 3) understands none. Finger counts are answered whenever the patient
// can speak (see fingers_answer).
std::string refusal(ExamCommand command, const Findings& findings);

// The face a command makes at full strength, each side scaled by what its muscles can do:
// the weak corner barely lifts in a grimace and leaks air in a cheek puff; the eye closes
// incompletely at grade 3 and in a peripheral palsy, and the eyeball rolls up behind it
// (Bell's phenomenon); the tongue points to the affected side with tongue_deviation; under a
// pen light each pupil constricts as its reaction allows (brisk, sluggish, fixed), the lit
// one directly and the other consensually.
render::MorphWeights command_weights(ExamCommand command, const Findings& findings);

// Which of the patient's named lines answers a finger count held on `field` (the patient's
// own side): "fingers_seen", "fingers_unsure" (a partial hemianopia, 3 = 1) or
// "fingers_unseen" (complete, 2, on the affected side; bilateral, 3, on both).
std::string fingers_answer(Side field, const Findings& findings);

// A line as an aphasic patient says it (NIHSS 9): at 1 about one word in six is a
// paraphasia (a near word, "cheek" for "chin", or a sound slip, "tousing" for "touching")
// with a word-finding pause before some; at 2 four words in ten, with more pauses; at 3 the
// patient is mute (empty). The same line, grade and seed give the same words. Pure.
std::string aphasic(const std::string& line, int language, uint64_t seed);

}  // namespace touchshell::patient
