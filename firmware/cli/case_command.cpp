// touchshell case check|list: a case file checked as the appliance reads it, and the library.
#include <fmt/format.h>

#include <memory>

#include "commands.h"
#include "touchshell/app/case_library.h"

namespace touchshell::cli {
namespace {

std::string trigger_words(const patient::CaseTrigger& w) {
  switch (w.kind) {
    case patient::CaseTrigger::Kind::time: return w.after_previous ? fmt::format("{:.0f} s after the step before", w.at_s) : fmt::format("at {:.0f} s", w.at_s);
    case patient::CaseTrigger::Kind::touch: return fmt::format("on a touch on the {}", patient::region_name(w.region));
    case patient::CaseTrigger::Kind::command: return fmt::format("on the command {}", w.command);
    case patient::CaseTrigger::Kind::next: return fmt::format("on the instructor's \"{}\"", w.label);
  }
  return "?";
}

// Each file: "ok" with its title and steps, or the error naming the field; exit 1 if any fails.
int case_check(const std::vector<std::string>& files, bool verbose) {
  int failed = 0;
  for (const std::string& f : files) {
    auto c = app::read_case_file(f);
    if (!c) {
      fmt::print(stderr, "{}\n", c.error().message);
      ++failed;
      continue;
    }
    fmt::print("{}: ok: \"{}\", {} steps, last known well {:.0f} min before the start\n", f, c->title, c->steps.size(), c->last_known_well_min);
    if (!verbose) continue;
    for (size_t i = 0; i < c->steps.size(); ++i) fmt::print("  {}. {} ({})\n", i + 1, c->steps[i].label, trigger_words(c->steps[i].when));
  }
  return failed == 0 ? kExitOk : kExitFailure;
}

int case_list(const std::string& dir) {
  auto library = app::read_case_library(dir.empty() ? app::default_cases_dir() : std::filesystem::path(dir));
  if (print_if_failed(library)) return kExitFailure;
  for (const patient::Case& c : library->cases) fmt::print("{:<16} {}\n", c.id, c.title);
  for (const std::string& p : library->problems) fmt::print(stderr, "{}\n", p);
  return library->problems.empty() ? kExitOk : kExitFailure;
}

}  // namespace

void add_case_commands(CLI::App& app, int& result) {
  CLI::App* group = app.add_subcommand("case", "Training cases (docs/cases.md)");
  group->require_subcommand(1);
  auto* check = group->add_subcommand("check", "Check case files as the appliance reads them; errors name the field");
  auto files = std::make_shared<std::vector<std::string>>();
  auto verbose = std::make_shared<bool>(false);
  check->add_option("files", *files, "Case files (JSON)")->required()->check(CLI::ExistingFile);
  check->add_flag("-v,--verbose", *verbose, "List each file's steps");
  check->callback([&result, files, verbose] { result = case_check(*files, *verbose); });
  auto* list = group->add_subcommand("list", "The case library's cases");
  auto dir = std::make_shared<std::string>();
  list->add_option("--dir", *dir, "The library's folder (default: the installed one, else the source tree's cases/)");
  list->callback([&result, dir] { result = case_list(*dir); });
}

}  // namespace touchshell::cli
