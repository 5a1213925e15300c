// touchshell store check|stress: the appliance's store looked over, and a workload for the
// power-loss test (tests/store): calibration commits and session writes in a loop until it
// is killed.
#include <fmt/format.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <random>

#include "commands.h"
#include "touchshell/store/store.h"

namespace touchshell::cli {
namespace {

int fail(const std::string& message) {
  fmt::print(stderr, "{}\n", message);
  return kExitFailure;
}

// Opens the store and checks it: sqlite's integrity check, one active calibration per shell
// that has any, and every active calibration's lookup table whole. JSON out; exit 1 if any
// check fails.
int store_check(const std::string& dir) {
  auto store = store::Store::open(dir);
  if (!store) return fail(store.error().message);
  nlohmann::json out;
  bool ok = true;
  auto integrity = (*store)->integrity_check();
  if (!integrity) return fail(integrity.error().message);
  out["integrity"] = *integrity;
  ok = ok && *integrity == "ok";
  out["schema_version"] = (*store)->schema_version();
  auto shells = (*store)->shells();
  if (!shells) return fail(shells.error().message);
  for (const std::string& shell : *shells) {
    auto all = (*store)->calibrations(shell);
    if (!all) return fail(all.error().message);
    int active = 0, retired = 0;
    for (const auto& c : *all) active += c.status == store::CalibrationStatus::active, retired += c.status == store::CalibrationStatus::retired;
    auto current = (*store)->active_calibration(shell);
    if (!current) return fail(current.error().message);
    nlohmann::json s = {{"calibrations", all->size()}, {"active", active}};
    if (*current) {
      const Status blob = (*store)->check_blob((*current)->lut_hash);
      s["active_id"] = (*current)->id;
      s["active_lut"] = blob ? "ok" : blob.error().message;
      ok = ok && static_cast<bool>(blob);
    }
    // Exactly one active, or none yet when nothing was ever activated (only candidates).
    ok = ok && (active == 1 || (active == 0 && retired == 0));
    out["shells"][shell] = s;
  }
  auto sessions = (*store)->sessions();
  if (!sessions) return fail(sessions.error().message);
  out["sessions"] = sessions->size();
  out["ok"] = ok;
  fmt::print("{}\n", out.dump(2));
  return ok ? kExitOk : kExitFailure;
}

// Calibration commits and session writes, over and over, until killed. Says "writing" on
// standard error once the store is open.
int store_stress(const std::string& dir, uint64_t seed, int rounds) {
  auto store = store::Store::open(dir);
  if (!store) return fail(store.error().message);
  // The power-loss test counts its random delay from here, so that a slow start on a loaded
  // machine does not move the kills before the first write.
  fmt::print(stderr, "store stress: writing\n");
  std::mt19937_64 rng(seed);
  for (int round = 0; rounds <= 0 || round < rounds; ++round) {
    // A "lookup table" of 64-512 KB, a candidate, then the switch.
    std::string lut(64 * 1024 * (1 + rng() % 8), '\0');
    for (char& c : lut) c = static_cast<char>(rng());
    auto hash = (*store)->put_blob(lut);
    if (!hash) return fail(hash.error().message);
    const std::string shell = rng() % 4 == 0 ? "cartoon" : "human";
    auto id = (*store)->add_calibration(shell, *hash, fmt::format("calibrations/{}", round), {{"round", round}, {"rms_px", 0.2}}, store::wall_now());
    if (!id) return fail(id.error().message);
    if (auto s = (*store)->activate_calibration(*id); !s) return fail(s.error().message);
    if (rng() % 5 == 0) {
      auto history = (*store)->calibrations(shell);
      if (!history) return fail(history.error().message);
      if (history->size() > 1) {
        if (auto s = (*store)->roll_back(shell); !s) return fail(s.error().message);
      }
    }
    // A session with a burst of events.
    auto session = (*store)->begin_session(shell, store::wall_now());
    if (!session) return fail(session.error().message);
    std::vector<store::EventRecord> events;
    for (int k = 0; k < 20; ++k) events.push_back({0, *session, store::wall_now(), "touch", "cheek_left", "normal", {{"k", k}}});
    if (auto s = (*store)->add_events(*session, events); !s) return fail(s.error().message);
    if (auto s = (*store)->end_session(*session, store::wall_now()); !s) return fail(s.error().message);
    if (auto s = (*store)->set_setting("fusion.min_confidence", 0.9 + 0.01 * static_cast<double>(rng() % 5)); !s) return fail(s.error().message);
  }
  return kExitOk;
}

}  // namespace

void add_store_commands(CLI::App& app, int& result) {
  CLI::App* store = app.add_subcommand("store", "The appliance's store (sqlite and blobs)");
  store->require_subcommand(1);
  auto dir = std::make_shared<std::string>();
  CLI::App* check = store->add_subcommand("check", "Check a store: integrity, one active calibration per shell, the tables' blobs (JSON)");
  check->add_option("--dir", *dir, "the store's folder")->required();
  check->callback([dir, &result] { result = store_check(*dir); });
  auto sdir = std::make_shared<std::string>();
  auto seed = std::make_shared<uint64_t>(1);
  auto rounds = std::make_shared<int>(0);
  CLI::App* stress = store->add_subcommand("stress", "Commit calibrations and sessions in a loop (for the power-loss test; 0 rounds: until killed)");
  stress->add_option("--dir", *sdir, "the store's folder")->required();
  stress->add_option("--seed", *seed, "random seed")->capture_default_str();
  stress->add_option("--rounds", *rounds, "rounds, 0 for no end")->capture_default_str()->check(CLI::NonNegativeNumber);
  stress->callback([sdir, seed, rounds, &result] { result = store_stress(*sdir, *seed, *rounds); });
}

}  // namespace touchshell::cli
