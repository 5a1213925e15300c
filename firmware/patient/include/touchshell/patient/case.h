#pragma once
// Cases: a training session as an instructor runs it. A case file (JSON) names the patient
// and the learning goals, when the patient was last known well, the findings at the start,
// the patient's own lines, and a timeline of steps. A step comes at a time on the case's
// clock or on a trigger (a touch on a region, an exam command given, the instructor's
// "next"), and sets findings (blended over its blend_s), has the patient say something, or
// shows the instructor a note. Pure: the file's text in, a Case or an error naming the
// field's path out; a CaseRun is the timeline's state, told the time and the triggers,
// returning what to do.

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/core/time.h"
#include "touchshell/patient/findings.h"
#include "touchshell/patient/patient.h"
#include "touchshell/patient/regions.h"

namespace touchshell::patient {

// The thrombolysis window from the time last known well (alteplase, ECASS III / AHA).
inline constexpr double kThrombolysisWindowS = 4.5 * 3600;

struct CaseTrigger {
  enum class Kind { time, touch, command, next };
  Kind kind = Kind::time;
  double at_s = 0;             // time: on the case's clock, from its start
  bool after_previous = false;  // time: at_s is from the step before it came, not from the start
  Region region = Region::none;  // touch: a touch down on this region
  std::string command;         // command: an exam command's id ("show_teeth")
  std::string label;           // next: what the instructor's button says ("Give glucose")
};
const char* to_string(CaseTrigger::Kind kind);

struct CaseStep {
  std::string label;                // the timeline's line for it ("The deficits worsen")
  CaseTrigger when;
  // The whole findings in force after it: the file's keys over those in force before it.
  std::optional<Findings> findings;
  double blend_s = 0.5;             // the face's change into them
  std::string say;                  // a line's id of the case's lines
  std::string say_text;             // or any text (the case's fields filled in)
  std::string note;                 // for the instructor
};

struct CasePatient {
  std::string name;
  int age = 0;
  std::vector<std::string> history;
};

struct Case {
  std::string id;     // the file's name without .json: the API's
  std::string title;
  std::vector<std::string> goals;
  CasePatient patient;
  double last_known_well_min = 0;  // minutes before the case's start
  Findings start;                  // in force when the case starts
  PatientLines lines;              // the defaults with the case's own over them
  std::vector<CaseStep> steps;
  nlohmann::json source;           // the file as read, stored with the session
};

// A case from its file's text. `id` is its name; `where` names it in errors
// ("cases/worsening.json: steps[2].findings.facial_palsy: ..."). Checked: every key known,
// each step's findings valid over those in force before it, times in order, regions,
// commands and line ids that exist.
Result<Case> case_from_json(const std::string& text, const std::string& id, const std::string& where);

// The case's fields in a line: {name}, {first_name}, {age}, {month} (the month now, in
// English). Unknown braces are left as they are. Pure.
std::string fill_fields(const std::string& text, const Case& c, int month_1_to_12);
// Every line of the case with its fields filled in.
PatientLines filled_lines(const Case& c, int month_1_to_12);

// What a step asks for when it comes.
struct CaseAction {
  size_t step = 0;
  std::optional<Findings> findings;  // the whole findings now in force
  double blend_s = 0.5;
  std::string say, say_text, note;
};

// The timeline. Steps come in order: each waits until the one before it has come, then for
// its time or its trigger. The case's clock runs `speed` times real time (a rehearsal) and
// stops while paused; "next" brings the waiting step now (for a timed one, the clock jumps
// to its time).
class CaseRun {
 public:
  // `month`: the month now (1 to 12), for the lines' {month}.
  CaseRun(Case c, Nanoseconds now, int month, double speed = 1);
  const Case& running() const { return case_; }

  // The steps due by `now` (timed ones), in order.
  std::vector<CaseAction> tick(Nanoseconds now);
  std::vector<CaseAction> touched(Region region, Nanoseconds now);
  std::vector<CaseAction> command_given(const std::string& command, Nanoseconds now);
  std::vector<CaseAction> next(Nanoseconds now);
  void pause(Nanoseconds now);
  void resume(Nanoseconds now);
  bool paused() const { return paused_at_.has_value(); }
  double speed() const { return speed_; }

  double clock_s(Nanoseconds now) const;  // the case's time since its start
  double since_last_known_well_s(Nanoseconds now) const { return case_.last_known_well_min * 60 + clock_s(now); }
  size_t steps_done() const { return done_; }
  bool finished() const { return done_ == case_.steps.size(); }
  const Findings& findings() const { return findings_; }  // in force
  // The panel's view: the clock, the window, each step and when it came.
  nlohmann::json state(Nanoseconds now) const;

 private:
  CaseAction fire(Nanoseconds now);
  double due_at_s(size_t step) const;  // a timed step's time on the clock (once the one before has come)
  // The waiting step, if `matches` its trigger, and the timed ones due after it.
  std::vector<CaseAction> triggered(const std::function<bool(const CaseTrigger&)>& matches, Nanoseconds now);

  Case case_;
  int month_;
  double speed_;
  Nanoseconds started_;
  double skipped_s_ = 0;           // the clock's jumps by "next"
  double paused_total_s_ = 0;
  std::optional<Nanoseconds> paused_at_;
  size_t done_ = 0;
  std::vector<double> came_at_s_;  // per step done, on the case's clock
  Findings findings_;
};

}  // namespace touchshell::patient
