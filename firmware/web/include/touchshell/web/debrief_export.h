#pragma once
// A debrief (patient/debrief.h) for the trainee's record: CSV, and one printable page.

#include <string>

#include "touchshell/patient/debrief.h"

namespace touchshell::web {

// One row per scored item, then the checklist, then the timeline.
std::string debrief_csv(const patient::Debrief& d);
// One printable page (A4): the score, the items missed, the checklist, the timeline.
std::string debrief_html(const patient::Debrief& d, const std::string& session_label);

}  // namespace touchshell::web
