#pragma once
// The patient: what the trainee touches and the instructor sets. The scenario API is this
// class: typed commands (set the findings, say a line, act), the state (findings, what is
// being said, the blendshape weights now), and events on a bus for the store and the web.
//
// Touches come in with their region (from the lookup table's region channel). Touch downs
// that start within `stimulus_s` (0.3 s) of the first form one stimulus, answered once it has
// closed: the patient names where it was touched ("both my cheeks" for two at once), not
// again for the same place within `repeat_s`. The side of a touch is where it is on the
// fitted face, left or right of the midline, so a midline region has two sides. On the
// affected side, sensory loss 1 makes the touch feel dull and 2 unfelt; extinction 1 loses
// that side's touch when the other side is touched at once, and 2 ignores that side. Every
// touch is published with why it was or was not answered. A touch that starts on a lip or an eye and moves
// drives that blendshape by how far the finger has moved along the blendshape's own
// displacement there, as the paper did; on release it springs back.
//
// Not thread-safe: one thread (the appliance's main loop) calls it; the render thread gets
// the weights through Latest.

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "touchshell/core/event_bus.h"
#include "touchshell/core/time.h"
#include "touchshell/patient/exam.h"
#include "touchshell/patient/findings.h"
#include "touchshell/patient/regions.h"
#include "touchshell/patient/speech.h"
#include "touchshell/render/head_content.h"

namespace touchshell::patient {

enum class TouchPhase { down, move, up };

struct TouchInput {
  uint32_t id = 0;
  TouchPhase phase = TouchPhase::down;
  Nanoseconds t = 0;
  Eigen::Vector3f gfx3 = Eigen::Vector3f::Zero();
  Region region = Region::none;
};

// Nonverbal actions the instructor can trigger.
enum class Action { happy, surprise, contempt, anger, close_eyes, pupil_dilation, brow_raise, tongue_out };
const char* to_string(Action action);
std::optional<Action> action_from_string(const std::string& name);
std::vector<std::string> action_names();  // every action's name, for a list to choose from

struct PatientLines {
  std::map<Region, std::string> touched;  // "That's my forehead." ...; a region missing here says nothing
  std::string dull = "It feels a bit dull on this side.";  // one touch, felt dull (sensory 1)
  // Two places touched at once: a mirrored pair ({parts}: cheeks, eyes, ears) or any two
  // ({a}, {b}: the regions' names); `duller` is added when one of them felt dull ({side}).
  std::string both = "You're touching both my {parts}.";
  std::string two = "You're touching my {a} and my {b}.";
  std::string duller = "It feels duller on the {side}.";
  std::map<std::string, std::string> named;  // the instructor's: greeting, pain, confusion, month, age, ...
  // The exam's answers that the findings choose: fingers_seen, fingers_unsure and
  // fingers_unseen (the visual fields), month_wrong and age_wrong (the questions, 1b).
  std::map<std::string, std::string> exam;
  double repeat_s = 3.0;  // the same place is not named again within this
};
PatientLines default_lines();
// Lines from JSON ({"touched": {"forehead": "..."}, "dull": "...", "both": "...", "two": "...",
// "duller": "...", "named": {...}, "exam": {...}, "repeat_s": 3}); keys left out keep the
// defaults; errors name the key.
Result<PatientLines> lines_from_json(const std::string& text);
Result<PatientLines> lines_from_json(const nlohmann::json& j);

struct PatientEvent {
  enum class Kind { touched, response_started, response_finished, mode_changed, action_started, command_given };
  Kind kind = Kind::touched;
  Nanoseconds t = 0;
  Region region = Region::none;  // touched
  int side = 0;                  // touched: where on the face, +1 left of the midline, -1 right, 0 on it
  int stimulus = 0;              // touched, and the answer to it: touches at once share the number
  std::string text;              // what is said; the action's or the command's name
  // touched: "named", "dull" (answered), or why not: "no_sensation" (sensory 2),
  // "extinguished" (extinction 1, the other side touched at once), "inattention"
  // (extinction 2), "unroused" (consciousness 2, not touched often enough yet),
  // "unresponsive" (consciousness 3), "mute" (language 3), "repeat", "busy" (speaking),
  // "no_line". command_given: "obeyed", or why not: "not_understood", "unroused",
  // "unresponsive", "mute".
  std::string reason;
  Findings findings;             // mode_changed: the new ones
};
const char* to_string(PatientEvent::Kind kind);

struct PatientOptions {
  PatientLines lines = default_lines();
  double blend_s = 0.5;           // switching findings blends over this
  double spring_back_s = 0.12;    // a released drag's time constant
  double drag_pick_mm = 12;       // a drag takes the blendshape's displacement within this of the touch
  double stimulus_s = 0.3;        // touch downs this close to the first are one stimulus (double stimulation)
  double midline_mm = 3;          // a touch this close to the face's midline is on neither side
  double slow_s = 1.2;            // drowsy (consciousness 1): an answer comes this much later
  double pursuit_s = 0.04;        // following a target, the eyes' time constant
  double full_gaze_mm = 60;       // a target this far from the face's middle turns the eyes fully
  double rouse_window_s = 6;      // obtunded (2): answers once touched rouse_touches times within this
  int rouse_touches = 3;
  bool idle_life = true;          // blinks, small eye movements and breathing between commands
  uint64_t seed = 1;              // the aphasia's words and the idle life's timing
};

class Patient {
 public:
  // `fitted`: the content as drawn (GFX3), for the drags' directions. `speech` and `audio`
  // may be null (then lines are published but not heard); `events` may be null.
  Patient(PatientOptions options, const render::HeadContent& fitted, Speech* speech, AudioSink* audio, EventBus<PatientEvent>* events);

  // The face blends into them over `blend_s` (empty: the options' blend_s).
  Status set_findings(const Findings& findings, Nanoseconds now, std::optional<double> blend_s = std::nullopt);
  // The lines said from now on (a case's own); the defaults are default_lines().
  void set_lines(PatientLines lines) { options_.lines = std::move(lines); }
  const PatientLines& lines() const { return options_.lines; }
  const Findings& findings() const { return target_; }
  void set_idle_life(bool on) { options_.idle_life = on; }
  void touch(const TouchInput& touch);
  Status say(const std::string& line_id, Nanoseconds now);  // a named line
  // Any text, as this patient says it (aphasia applied); refused when unresponsive or mute.
  Status say_text(const std::string& text, const std::string& name, Nanoseconds now);
  Status act(Action action, Nanoseconds now);
  // An exam command: obeyed or not as the findings say (a command_given event with the
  // reason), the face it makes, or for a finger count the answer.
  Status command(ExamCommand command, Nanoseconds now);
  // "Follow my finger": the eyes turn to a point on the face (GFX3), reaching it within
  // about 150 ms, as far as the gaze finding lets them (at 2 not past the midline toward the
  // weak side, at 1 half way); empty, or no new point for 3 s, and they go back to rest.
  void look_at(std::optional<Eigen::Vector3f> gfx3, Nanoseconds now);

  // Every blendshape's weight now: the findings at rest (blended while switching), the
  // actions' and commands' envelopes scaled by each side's strength, blinks and the idle
  // eye movements, the drags, and the mouth while speaking.
  render::MorphWeights weights(Nanoseconds now) const;
  bool speaking(Nanoseconds now) const;
  // The current utterance, if any (tests and the web's audio).
  const Utterance* utterance() const { return speech_now_ ? &speech_now_->utterance : nullptr; }
  // Finishes what has ended by `now` (response_finished events).
  void tick(Nanoseconds now);

 private:
  struct Drag {
    std::string morph;
    Eigen::Vector3f start, direction;  // the blendshape's displacement at the start point
    float weight = 0;
    bool released = false;
    Nanoseconds released_at = 0;
    float released_weight = 0;
    bool lifts_lid = false;  // an eye drag: also opens a closed lid
    std::string lid;         // eyelid_upper_L/R
  };
  struct Speaking {
    Utterance utterance;
    Nanoseconds start = 0;
  };
  struct Expression {
    render::MorphWeights full;  // at the hold, as the findings allowed when it began
    double hold_s = 0;
    Nanoseconds start = 0;
  };
  struct Blink {
    Nanoseconds start = 0;
    double left = 1, right = 1;  // how far each lid closes
  };
  struct Stimulus {
    int number = 0;
    Nanoseconds first_down = 0;
    std::vector<TouchInput> touches;
  };
  void publish(const PatientEvent& e);
  int side_of(const TouchInput& t) const;
  void answer(const Stimulus& stimulus, Nanoseconds now);
  Status speak(const std::string& text, const std::string& name, Nanoseconds now, int stimulus);
  std::string reason_unanswered(Nanoseconds now);
  void add_life(render::MorphWeights& w, Nanoseconds now) const;
  std::optional<Eigen::Vector2d> look_now(Nanoseconds now) const;  // the gaze while following: +x left, +y up, each -1 to 1
  render::MorphWeights resting_now(Nanoseconds now) const;
  std::optional<Drag> start_drag(const TouchInput& t) const;

  PatientOptions options_;
  Speech* speech_;
  AudioSink* audio_;
  EventBus<PatientEvent>* events_;
  render::MorphWeights from_rest_;  // the face at rest when the findings last changed
  Findings target_;
  Nanoseconds switched_at_ = -1;
  double blend_now_s_ = 0.5;  // this switch's blend
  std::map<uint32_t, Drag> drags_;
  std::map<std::string, Nanoseconds> last_named_;  // by what was named: a region's id, or two joined
  std::optional<Stimulus> pending_;                // touches still gathering into one stimulus
  int stimuli_ = 0;
  std::unique_ptr<FaceLocator> locator_;           // the touch's side; null: the region's side
  std::optional<Speaking> speech_now_;
  std::vector<Expression> expressions_;
  std::vector<Blink> blinks_;                      // corneal blinks (spontaneous ones follow from the time)
  std::vector<Nanoseconds> recent_stimuli_;        // for rousing an obtunded patient
  Nanoseconds roused_at_ = -1;
  uint64_t utterances_ = 0;
  std::optional<Eigen::Vector2d> look_to_;  // the gaze the target asks for
  Eigen::Vector2d look_from_ = Eigen::Vector2d::Zero();
  Nanoseconds look_since_ = 0;
  // Per blendshape, the skin's vertices that move and how (GFX3).
  struct Displacement {
    std::vector<Eigen::Vector3f> at, delta;
  };
  std::map<std::string, Displacement> displacements_;
};

}  // namespace touchshell::patient
