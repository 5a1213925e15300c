#pragma once
// The debrief after a case: the trainee's own NIHSS scored item by item against the
// findings the case had set when it was entered, a checklist of what the exam should have
// included (from the session's log), and the timeline of touches, answers, commands and
// finding changes against the case's steps. Pure: the session's log in, the debrief out
// (the web's debrief_export.h writes it as CSV and a printable page).
//
// The head shows the NIHSS items of the face, speech and awareness; the limbs' items (5
// motor arm, 6 motor leg, 7 limb ataxia) are not on the head, so they are not scored.

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/patient/findings.h"

namespace touchshell::patient {

struct NihssItem {
  const char* id;    // "1a", ..., "11": the scale's own numbering
  const char* name;  // "Level of consciousness"
  int top;           // the item's highest score
};
const std::vector<NihssItem>& nihss_items();

using NihssScores = std::map<std::string, int>;  // by item id
// The scale as these findings score it (0 for each item in normal mode).
NihssScores nihss_of(const Findings& findings);
// A trainee's entry: {"1a": 0, "4": 2, ...}; items left out were not entered. An unknown
// item or a score out of its range is an error naming the item.
Result<NihssScores> nihss_from_json(const nlohmann::json& j);

// One entry of a session's log (the store's events, made neutral): its time from the
// session's start, kind, region and detail as the training mode records them.
struct SessionEntry {
  double t_s = 0;
  std::string kind, region;
  nlohmann::json detail;
};

struct ItemResult {
  std::string id, name;
  int expected = 0;
  std::optional<int> entered;
  bool correct = false;
};
struct NihssResult {
  std::vector<ItemResult> items;
  int expected_total = 0, entered_total = 0;
  std::vector<std::string> missed;  // the items entered wrong or not at all
  double at_s = 0;                  // when it was entered, from the case's start
};
NihssResult score_nihss(const NihssScores& entered, const Findings& truth);

struct ChecklistItem {
  std::string id, text;
  bool done = false;
  std::optional<double> at_s;  // when it was done, from the case's start
};

struct Debrief {
  std::string case_id, case_title, trainee;  // case_id empty: no case was run in the session
  std::optional<size_t> run;                 // which of the session's case runs (0 the first)
  std::optional<NihssResult> score;          // the last entry's
  std::vector<ChecklistItem> checklist;
  // When the first entry that scored an abnormal item right came, if any.
  std::optional<double> first_correct_s;
  // The case's part of the log: touches (as the patient took them), answers, commands,
  // lines, finding changes, steps and notes.
  std::vector<SessionEntry> timeline;
};
// The session's case runs, in order: a session is a whole run of training, and may hold
// several cases.
struct CaseRunInfo {
  size_t run = 0;
  std::string case_id, title;
  double t_s = 0;  // its start
};
std::vector<CaseRunInfo> case_runs(const std::vector<SessionEntry>& log);

// One case run of the log (`run`, 0 the first; empty or past the last: the last), from its
// start to the next run's start; without a case, the whole log. A trainee's entry belongs to
// the run its detail's "run" names, or, naming none, to the run whose window it falls in, so
// an entry for a case may follow its end and even the next case's start. It is scored
// against the findings in force when it was entered, or at the case's end if it came after.
// Times are the trainee's: real seconds from the case's start (a rehearsal at a faster
// speed runs the case's clock, not these).
Debrief debrief(const std::vector<SessionEntry>& log, std::optional<size_t> run = std::nullopt);

nlohmann::json to_json(const Debrief& d);
// A timeline entry in words ("touched cheek_left (left): dull").
std::string timeline_text(const SessionEntry& e);

}  // namespace touchshell::patient
