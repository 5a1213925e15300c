#include "touchshell/web/debrief_export.h"

#include <fmt/format.h>

#include <algorithm>

#include "touchshell/web/request.h"

namespace touchshell::web {

using patient::ChecklistItem;
using patient::Debrief;
using patient::ItemResult;
using patient::SessionEntry;
using patient::timeline_text;

namespace {

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string clock(double t_s) {
  const int s = static_cast<int>(std::max(0.0, t_s));
  return fmt::format("{}:{:02d}", s / 60, s % 60);
}

}  // namespace

std::string debrief_csv(const Debrief& d) {
  std::string out = "section,id,name,expected,entered,correct_or_done,time_s\r\n";
  if (d.score) {
    for (const ItemResult& i : d.score->items) {
      out += fmt::format("nihss,{},{},{},{},{},{:.1f}\r\n", i.id, csv_field(i.name), i.expected, i.entered ? std::to_string(*i.entered) : "", i.correct ? "yes" : "no",
                         d.score->at_s);
    }
    out += fmt::format("nihss,total,Total,{},{},,\r\n", d.score->expected_total, d.score->entered_total);
  }
  for (const ChecklistItem& c : d.checklist) {
    out += fmt::format("checklist,{},{},,,{},{}\r\n", c.id, csv_field(c.text), c.done ? "yes" : "no", c.at_s ? fmt::format("{:.1f}", *c.at_s) : "");
  }
  for (const SessionEntry& e : d.timeline) out += fmt::format("timeline,{},{},,,,{:.1f}\r\n", e.kind, csv_field(timeline_text(e)), e.t_s);
  return out;
}

std::string debrief_html(const Debrief& d, const std::string& session_label) {
  std::string h = "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>Debrief</title><style>"
                  "@page{size:A4;margin:14mm}body{font:10pt sans-serif;color:#111}h1{font-size:15pt;margin:0 0 4pt}"
                  "table{border-collapse:collapse;width:100%;margin:6pt 0}td,th{border:1px solid #999;padding:2pt 4pt;text-align:left}"
                  ".wrong{background:#fdd}.timeline td{font-size:8pt}</style></head><body>";
  h += fmt::format("<h1>Debrief: {}</h1><p>{} &middot; trainee: <b>{}</b></p>", html_escape(d.case_title.empty() ? "no case" : d.case_title),
                   html_escape(session_label), html_escape(d.trainee.empty() ? "(not named)" : d.trainee));
  if (d.score) {
    h += fmt::format("<p>NIHSS (the head's items): entered <b>{}</b>, the case's <b>{}</b>; items missed: <b>{}</b></p>", d.score->entered_total,
                     d.score->expected_total, d.score->missed.empty() ? std::string("none") : html_escape(fmt::format("{}", fmt::join(d.score->missed, ", "))));
    h += "<table><tr><th>Item</th><th>Entered</th><th>The case's</th></tr>";
    for (const ItemResult& i : d.score->items) {
      h += fmt::format("<tr class=\"{}\"><td>{} {}</td><td>{}</td><td>{}</td></tr>", i.correct ? "" : "wrong", i.id, html_escape(i.name),
                       i.entered ? std::to_string(*i.entered) : "&ndash;", i.expected);
    }
    h += "</table>";
  } else {
    h += "<p>No NIHSS was entered.</p>";
  }
  h += "<table><tr><th>Checklist</th><th>Done</th></tr>";
  for (const ChecklistItem& c : d.checklist) {
    h += fmt::format("<tr class=\"{}\"><td>{}</td><td>{}</td></tr>", c.done ? "" : "wrong", html_escape(c.text), c.done ? "at " + clock(*c.at_s) : "no");
  }
  h += "</table>";
  if (d.first_correct_s) h += fmt::format("<p>First correct abnormal finding entered at {}.</p>", clock(*d.first_correct_s));
  h += "<table class=\"timeline\"><tr><th>Time</th><th>What happened</th></tr>";
  size_t shown = 0;
  for (const SessionEntry& e : d.timeline) {
    if (e.kind == "response_started" || ++shown > 60) continue;  // one page: the answers are in the touches' and commands' rows
    h += fmt::format("<tr><td>{}</td><td>{}</td></tr>", clock(e.t_s), html_escape(timeline_text(e)));
  }
  if (shown > 60) h += fmt::format("<tr><td></td><td>... and {} more (the CSV has them all)</td></tr>", shown - 60);
  h += "</table></body></html>";
  return h;
}

}  // namespace touchshell::web
