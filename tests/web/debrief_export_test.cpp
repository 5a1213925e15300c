// The debrief's exports: the CSV's rows and the printable page.
#include "touchshell/web/debrief_export.h"

#include <gtest/gtest.h>

#include <string>

namespace touchshell::web {
namespace {

patient::Debrief scored() {
  patient::Findings f;
  f.mode = patient::Mode::neurological;
  f.facial_palsy = 2;
  f.sensory = 1;
  std::vector<patient::SessionEntry> log = {
      {0, "case", "none", {{"event", "started"}, {"id", "worsening"}, {"title", "Worsening <stroke>"}}},
      {0, "mode_change", "none", {{"findings", patient::to_json(f)}}},
      {30, "touched", "cheek_left", {{"side", "left"}, {"stimulus", 1}, {"reason", "dull"}}},
      {90, "nihss", "none", {{"trainee", "J. Nurse, RN"}, {"items", {{"4", 2}, {"8", 0}}}}}};
  return patient::debrief(log);
}

TEST(DebriefExport, CsvHasEachItemTheTotalTheChecklistAndTheTimeline) {
  const std::string csv = debrief_csv(scored());
  EXPECT_EQ(csv.rfind("section,id,name,expected,entered,correct_or_done,time_s\r\n", 0), 0u);
  EXPECT_NE(csv.find("nihss,4,Facial palsy,2,2,yes,90.0\r\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("nihss,8,Sensory,1,0,no,90.0\r\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("nihss,1a,Level of consciousness,0,,no,90.0\r\n"), std::string::npos) << csv;  // not entered
  EXPECT_NE(csv.find("nihss,total,Total,3,2,,\r\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("checklist,sensation_both_sides,Sensation tested on both sides of the face,,,no,\r\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("timeline,touched,touched cheek_left (left): dull,,,,30.0\r\n"), std::string::npos) << csv;
}

TEST(DebriefExport, ThePageEscapesWhatPeopleTypedAndMarksWhatWasMissed) {
  const std::string html = debrief_html(scored(), "session 7");
  EXPECT_NE(html.find("Worsening &lt;stroke&gt;"), std::string::npos);
  EXPECT_EQ(html.find("<stroke>"), std::string::npos);
  EXPECT_NE(html.find("J. Nurse, RN"), std::string::npos);
  EXPECT_NE(html.find("session 7"), std::string::npos);
  EXPECT_NE(html.find("entered <b>2</b>, the case's <b>3</b>"), std::string::npos) << html;
  EXPECT_NE(html.find("<tr class=\"wrong\"><td>8 Sensory</td><td>0</td><td>1</td></tr>"), std::string::npos) << html;
  EXPECT_NE(html.find("@page{size:A4"), std::string::npos);
}

TEST(DebriefExport, APageWithoutAnEntrySaysSo) {
  EXPECT_NE(debrief_html(patient::debrief({}), "s").find("No NIHSS was entered"), std::string::npos);
}

}  // namespace
}  // namespace touchshell::web
