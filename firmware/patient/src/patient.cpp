#include "touchshell/patient/patient.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "touchshell/core/log.h"
#include "touchshell/patient/exam.h"

namespace touchshell::patient {
namespace {

double seconds_between(Nanoseconds a, Nanoseconds b) { return static_cast<double>(b - a) / 1e9; }
double smoothstep01(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

struct ActionInfo {
  Action action;
  const char* name;
  double hold_s;
};
constexpr ActionInfo kActions[] = {
    {Action::happy, "happy", 1.8},          {Action::surprise, "surprise", 1.5},
    {Action::contempt, "contempt", 1.5},    {Action::anger, "anger", 1.8},
    {Action::close_eyes, "close_eyes", 2.5}, {Action::pupil_dilation, "pupil_dilation", 3.0},
    {Action::brow_raise, "brow_raise", 1.5}, {Action::tongue_out, "tongue_out", 2.0},
};
constexpr double kAttack = 0.25, kRelease = 0.5;

const ActionInfo& action_info(Action a) {
  for (const ActionInfo& i : kActions) {
    if (i.action == a) return i;
  }
  return kActions[0];
}

// An action's blendshapes at full strength, each side scaled by what its muscles can do.
render::MorphWeights action_weights(Action a, const Findings& f) {
  const SideStrength l = strength(f, Side::left), r = strength(f, Side::right);
  switch (a) {
    case Action::happy:
      return {{"smile_L", static_cast<float>(l.lower)}, {"smile_R", static_cast<float>(r.lower)},
              {"lips_wide_L", static_cast<float>(0.3 * l.lower)}, {"lips_wide_R", static_cast<float>(0.3 * r.lower)},
              {"eyelid_lower_L", static_cast<float>(0.25 * l.upper)}, {"eyelid_lower_R", static_cast<float>(0.25 * r.upper)}};
    case Action::surprise:
      return {{"brow_raise_L", static_cast<float>(l.upper)}, {"brow_raise_R", static_cast<float>(r.upper)},
              {"eye_wide_L", 1.0f}, {"eye_wide_R", 1.0f}, {"jaw_open", 0.5f}};
    case Action::contempt:
      return {{"smile_R", static_cast<float>(0.6 * r.lower)}};
    case Action::anger:
      return {{"brow_lower_L", static_cast<float>(l.upper)}, {"brow_lower_R", static_cast<float>(r.upper)}, {"nose_wrinkle", 0.6f},
              {"lips_pucker_L", static_cast<float>(0.3 * l.lower)}, {"lips_pucker_R", static_cast<float>(0.3 * r.lower)}};
    case Action::close_eyes:
      // A complete palsy leaves the lid unable to close fully.
      return {{"eyelid_upper_L", static_cast<float>(0.5 + 0.5 * l.upper)}, {"eyelid_upper_R", static_cast<float>(0.5 + 0.5 * r.upper)}};
    case Action::pupil_dilation:
      return {{"pupil_dilate_L", 1.0f}, {"pupil_dilate_R", 1.0f}};
    case Action::brow_raise:
      return {{"brow_raise_L", static_cast<float>(l.upper)}, {"brow_raise_R", static_cast<float>(r.upper)}};
    case Action::tongue_out:
      return {{"tongue_out", 1.0f}, {"jaw_open", 0.4f}};
  }
  return {};
}

// A number in [0, 1) for an index, the same for the same seed: the idle life's timing.
double unit(uint64_t seed, int64_t k) {
  uint64_t z = seed + 0x9e3779b97f4a7c15ull * static_cast<uint64_t>(k + (1ll << 40));  // splitmix64
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return static_cast<double>((z ^ (z >> 31)) >> 11) / 9007199254740992.0;
}

// How far a lid is shut `t` seconds into a blink: down in 80 ms, up again in 160 ms.
double blink_shape(double t) {
  if (t < 0 || t > 0.24) return 0;
  return t < 0.08 ? smoothstep01(t / 0.08) : 1 - smoothstep01((t - 0.08) / 0.16);
}

void add(render::MorphWeights& to, const render::MorphWeights& w, double k) {
  for (const auto& [name, value] : w) to[name] += static_cast<float>(k * value);
}

// A line with its {fields} filled in.
std::string filled(std::string line, const std::vector<std::pair<std::string, std::string>>& fields) {
  for (const auto& [name, value] : fields) {
    const std::string mark = "{" + name + "}";
    for (size_t at = line.find(mark); at != std::string::npos; at = line.find(mark, at + value.size())) line.replace(at, mark.size(), value);
  }
  return line;
}

// What a mirrored pair of regions is called together: "cheeks"; empty if they are not one.
std::string pair_name(Region a, Region b) {
  const auto is = [&](Region x, Region y) { return (a == x && b == y) || (a == y && b == x); };
  if (is(Region::cheek_left, Region::cheek_right)) return "cheeks";
  if (is(Region::eye_left, Region::eye_right)) return "eyes";
  if (is(Region::ear_left, Region::ear_right)) return "ears";
  return "";
}

}  // namespace

const char* to_string(Action a) { return action_info(a).name; }
std::vector<std::string> action_names() {
  std::vector<std::string> names;
  for (const ActionInfo& i : kActions) names.emplace_back(i.name);
  return names;
}

std::optional<Action> action_from_string(const std::string& name) {
  for (const ActionInfo& i : kActions) {
    if (name == i.name) return i.action;
  }
  return std::nullopt;
}

const char* to_string(PatientEvent::Kind k) {
  switch (k) {
    case PatientEvent::Kind::touched: return "touched";
    case PatientEvent::Kind::response_started: return "response_started";
    case PatientEvent::Kind::response_finished: return "response_finished";
    case PatientEvent::Kind::mode_changed: return "mode_changed";
    case PatientEvent::Kind::action_started: return "action_started";
    case PatientEvent::Kind::command_given: return "command";
  }
  return "?";
}

Patient::Patient(PatientOptions options, const render::HeadContent& fitted, Speech* speech, AudioSink* audio, EventBus<PatientEvent>* events)
    : options_(std::move(options)), speech_(speech), audio_(audio), events_(events) {
  for (const render::ContentPart& p : fitted.parts) {
    if (p.name != render::kSkinPart) continue;
    for (const render::MorphTarget& m : p.morphs) {
      if (m.name != "lip_upper_up" && m.name != "lip_lower_down" && m.name != "eye_wide_L" && m.name != "eye_wide_R") continue;
      Displacement& d = displacements_[m.name];
      for (size_t i = 0; i < m.deltas.size(); ++i) {
        if (m.deltas[i].norm() < 1.0f) continue;
        d.at.push_back(p.positions[i]);
        d.delta.push_back(m.deltas[i]);
      }
    }
  }
  if (auto locator = FaceLocator::create(fitted)) {
    locator_ = std::make_unique<FaceLocator>(std::move(*locator));
  } else {
    log::category("patient").warn("a touch's side comes from its region's name: {}", locator.error().message);
  }
}

int Patient::side_of(const TouchInput& t) const {
  if (locator_ != nullptr) {
    if (const auto face = locator_->face_point(t.gfx3)) return side_at_face(face->x(), options_.midline_mm);
  }
  return region_side(t.region);
}

void Patient::publish(const PatientEvent& e) {
  log::category("patient").debug("{} {} {} {}", to_string(e.kind), region_id(e.region), e.text, e.reason);
  if (events_ != nullptr) events_->publish(e);
}

Status Patient::set_findings(const Findings& f, Nanoseconds now, std::optional<double> blend_s) {
  if (auto s = validate_findings(f); !s) return s;
  if (blend_s && !(*blend_s >= 0)) return make_error(fmt::format("patient: a blend of {} s; it must be 0 or more", *blend_s));
  // A switch during a blend starts from where the face is, not where it was heading.
  from_rest_ = resting_now(now);
  target_ = f;
  switched_at_ = now;
  blend_now_s_ = blend_s.value_or(options_.blend_s);
  PatientEvent e;
  e.kind = PatientEvent::Kind::mode_changed;
  e.t = now;
  e.findings = f;
  publish(e);
  return {};
}

std::optional<Patient::Drag> Patient::start_drag(const TouchInput& t) const {
  std::string morph, lid;
  if (t.region == Region::lip_upper) morph = "lip_upper_up";
  if (t.region == Region::lip_lower) morph = "lip_lower_down";
  if (t.region == Region::eye_left) morph = "eye_wide_L", lid = "eyelid_upper_L";
  if (t.region == Region::eye_right) morph = "eye_wide_R", lid = "eyelid_upper_R";
  const auto d = displacements_.find(morph);
  if (morph.empty() || d == displacements_.end()) return std::nullopt;
  float best = options_.drag_pick_mm * static_cast<float>(options_.drag_pick_mm);
  std::optional<Drag> out;
  for (size_t i = 0; i < d->second.at.size(); ++i) {
    const float dist2 = (d->second.at[i] - t.gfx3).squaredNorm();
    if (dist2 >= best) continue;
    best = dist2;
    Drag drag;
    drag.morph = morph;
    drag.start = t.gfx3;
    drag.direction = d->second.delta[i];
    drag.lifts_lid = !lid.empty();
    drag.lid = lid;
    out = drag;
  }
  return out;
}

void Patient::touch(const TouchInput& t) {
  tick(t.t);
  if (t.phase == TouchPhase::move) {
    const auto d = drags_.find(t.id);
    if (d != drags_.end() && !d->second.released) {
      const Eigen::Vector3f& dir = d->second.direction;
      d->second.weight = std::clamp((t.gfx3 - d->second.start).dot(dir) / dir.squaredNorm(), 0.0f, 1.0f);
    }
    return;
  }
  if (t.phase == TouchPhase::up) {
    const auto d = drags_.find(t.id);
    if (d != drags_.end()) {
      d->second.released = true;
      d->second.released_at = t.t;
      d->second.released_weight = d->second.weight;
    }
    return;
  }
  if (auto drag = start_drag(t)) drags_[t.id] = *drag;
  // The corneal reflex, at once: a touch on an eye blinks both (the other consensually),
  // each lid as far as its muscle closes it; not if the touch is not felt.
  if (t.region == Region::eye_left || t.region == Region::eye_right) {
    const Findings f = effective(target_);
    const int affected = f.affected == Side::left ? 1 : -1;
    if (!(f.mode == Mode::neurological && f.sensory >= 2 && side_of(t) == affected)) {
      blinks_.push_back({t.t, 0.5 + 0.5 * strength(f, Side::left).upper, 0.5 + 0.5 * strength(f, Side::right).upper});
    }
  }
  // Answered when the stimulus closes (tick), so that a second finger within stimulus_s
  // joins the first instead of being dropped while the first answer plays.
  if (!pending_) pending_ = Stimulus{++stimuli_, t.t, {}};
  pending_->touches.push_back(t);
  if (options_.stimulus_s <= 0) answer(*std::exchange(pending_, std::nullopt), t.t);
}

void Patient::answer(const Stimulus& s, Nanoseconds now) {
  const Findings f = effective(target_);
  const int affected = f.affected == Side::left ? 1 : -1;
  const bool neurological = f.mode == Mode::neurological;
  std::vector<PatientEvent> touched;
  for (const TouchInput& t : s.touches) {
    PatientEvent e;
    e.kind = PatientEvent::Kind::touched;
    e.t = t.t;
    e.region = t.region;
    e.side = side_of(t);
    e.stimulus = s.number;
    touched.push_back(e);
  }
  const bool other_side_touched = std::any_of(touched.begin(), touched.end(), [&](const PatientEvent& e) { return e.side == -affected && e.region != Region::none; });
  // Consciousness first: an obtunded patient answers only once touched again and again, an
  // unresponsive one never; a mute one feels but cannot say.
  std::erase_if(recent_stimuli_, [&](Nanoseconds at) { return seconds_between(at, s.first_down) > options_.rouse_window_s; });
  recent_stimuli_.push_back(s.first_down);
  std::string unanswered;
  if (f.consciousness >= 3) unanswered = "unresponsive";
  if (f.consciousness == 2 && recent_stimuli_.size() < static_cast<size_t>(options_.rouse_touches)) unanswered = "unroused";
  if (f.consciousness == 2 && unanswered.empty()) roused_at_ = now;
  if (unanswered.empty() && f.language >= 3) unanswered = "mute";
  // Why each touch is or is not felt; the ones felt, one per region (a named touch over a
  // dull one), in the order they came.
  std::vector<PatientEvent*> felt;
  for (PatientEvent& e : touched) {
    const bool on_affected = neurological && e.side == affected;
    if (e.region == Region::none || !options_.lines.touched.contains(e.region)) {
      e.reason = "no_line";
    } else if (on_affected && f.sensory >= 2) {
      e.reason = "no_sensation";  // a severe loss: the touch goes unnoticed
    } else if (on_affected && f.extinction >= 2) {
      e.reason = "inattention";  // that side is ignored, touched alone or not
    } else if (on_affected && f.extinction == 1 && other_side_touched) {
      e.reason = "extinguished";  // lost under double stimulation only
    } else {
      e.reason = on_affected && f.sensory == 1 ? "dull" : "named";
      const auto same = std::find_if(felt.begin(), felt.end(), [&](const PatientEvent* x) { return x->region == e.region; });
      if (same == felt.end()) {
        felt.push_back(&e);
      } else if ((*same)->reason == "dull" && e.reason == "named") {
        *same = &e;
      }
    }
  }
  std::string said;
  std::vector<std::string> ids;
  for (const PatientEvent* e : felt) ids.emplace_back(region_id(e->region));
  const std::string key = fmt::format("{}", fmt::join(ids, "+"));
  const auto last = last_named_.find(key);
  const bool repeat = last != last_named_.end() && seconds_between(last->second, now) < options_.lines.repeat_s;
  if (!felt.empty() && !repeat && !speaking(now)) {
    const bool dull = std::any_of(felt.begin(), felt.end(), [](const PatientEvent* e) { return e->reason == "dull"; });
    if (felt.size() == 1) {
      said = dull ? options_.lines.dull : options_.lines.touched.at(felt[0]->region);
    } else {
      const std::string parts = felt.size() == 2 ? pair_name(felt[0]->region, felt[1]->region) : "";
      std::vector<std::string> names;
      for (const PatientEvent* e : felt) names.emplace_back(region_name(e->region));
      const std::string last_name = names.back();
      names.pop_back();
      said = !parts.empty() ? filled(options_.lines.both, {{"parts", parts}})
                            : filled(options_.lines.two, {{"a", fmt::format("{}", fmt::join(names, ", my "))}, {"b", last_name}});
      if (dull) said += " " + filled(options_.lines.duller, {{"side", to_string(f.affected)}});
    }
  }
  if (!unanswered.empty()) said.clear();
  said = aphasic(said, f.language, options_.seed + utterances_);
  for (PatientEvent* e : felt) {
    if (said.empty()) e->reason = !unanswered.empty() ? unanswered : repeat ? "repeat" : "busy";
    e->text = said;
  }
  for (const PatientEvent& e : touched) publish(e);
  if (said.empty()) return;
  last_named_[key] = now;
  if (auto st = speak(said, key, now, s.number); !st) log::category("patient").warn("{}", st.error().message);
}

Status Patient::say(const std::string& id, Nanoseconds now) {
  const auto line = options_.lines.named.find(id);
  if (line == options_.lines.named.end()) {
    std::vector<std::string> ids;
    for (const auto& [k, v] : options_.lines.named) ids.push_back(k);
    return make_error(fmt::format("patient: no line \"{}\"; the lines are {}", id, fmt::join(ids, ", ")));
  }
  // The orientation questions (1b): the month wrong from 1, the age too at 2.
  const int questions = effective(target_).questions;
  const bool wrong = (id == "month" && questions >= 1) || (id == "age" && questions >= 2);
  const auto answer = options_.lines.exam.find(id + "_wrong");
  return say_text(wrong && answer != options_.lines.exam.end() ? answer->second : line->second, id, now);
}

Status Patient::say_text(const std::string& text, const std::string& name, Nanoseconds now) {
  const Findings f = effective(target_);
  if (f.consciousness >= 3) return make_error("patient: unresponsive (consciousness 3): the patient says nothing");
  if (f.language >= 3) return make_error("patient: mute (language 3): the patient says nothing");
  return speak(aphasic(text, f.language, options_.seed + utterances_), name, now, 0);
}

Status Patient::speak(const std::string& text, const std::string& name, Nanoseconds now, int stimulus) {
  tick(now);
  ++utterances_;  // the next utterance's aphasia differs
  PatientEvent started;
  started.kind = PatientEvent::Kind::response_started;
  started.t = now;
  started.text = text;
  started.reason = name;
  started.stimulus = stimulus;
  if (speech_ == nullptr) {
    publish(started);
    PatientEvent done = started;
    done.kind = PatientEvent::Kind::response_finished;
    publish(done);
    return {};
  }
  auto u = speech_->synthesize(text, speech_style(effective(target_).dysarthria));
  if (!u) return u.error();
  if (audio_ != nullptr) {
    if (auto s = audio_->play(*u, name); !s) return s;
  }
  if (speech_now_) {
    // A line said over another (the instructor's) ends the one before.
    PatientEvent cut;
    cut.kind = PatientEvent::Kind::response_finished;
    cut.t = now;
    cut.text = speech_now_->utterance.text;
    cut.reason = "interrupted";
    publish(cut);
  }
  speech_now_ = Speaking{std::move(*u), now};
  publish(started);
  return {};
}

Status Patient::act(Action a, Nanoseconds now) {
  tick(now);
  expressions_.push_back({action_weights(a, target_), action_info(a).hold_s, now});
  PatientEvent e;
  e.kind = PatientEvent::Kind::action_started;
  e.t = now;
  e.text = to_string(a);
  publish(e);
  return {};
}

Status Patient::command(ExamCommand c, Nanoseconds now) {
  tick(now);
  PatientEvent e;
  e.kind = PatientEvent::Kind::command_given;
  e.t = now;
  e.text = info(c).id;
  const std::string refused = refusal(c, target_);
  e.reason = refused.empty() ? "obeyed" : refused;
  publish(e);
  if (!refused.empty()) return {};
  if (c == ExamCommand::fingers_left || c == ExamCommand::fingers_right) {
    const std::string id = fingers_answer(c == ExamCommand::fingers_left ? Side::left : Side::right, target_);
    const auto line = options_.lines.exam.find(id);
    if (line == options_.lines.exam.end()) return make_error(fmt::format("patient: no exam line \"{}\"", id));
    return say_text(line->second, id, now);
  }
  expressions_.push_back({command_weights(c, target_), info(c).hold_s, now});
  return {};
}

void Patient::look_at(std::optional<Eigen::Vector3f> gfx3, Nanoseconds now) {
  look_from_ = look_now(now).value_or(Eigen::Vector2d::Zero());
  look_since_ = now;
  look_to_.reset();
  if (!gfx3 || locator_ == nullptr) return;
  const auto face = locator_->face_point(*gfx3, 20);
  if (!face) return;
  const Findings f = effective(target_);
  Eigen::Vector2d g(std::clamp(face->x() / options_.full_gaze_mm, -1.0, 1.0), std::clamp(face->y() / options_.full_gaze_mm, -1.0, 1.0));
  // A gaze palsy stops the eyes toward the weak side: at 2 at the midline, at 1 half way.
  if (f.best_gaze > 0) {
    const double weak = f.affected == Side::left ? 1 : -1, limit = f.best_gaze >= 2 ? 0.0 : 0.5;
    if (g.x() * weak > limit) g.x() = limit * weak;
  }
  look_to_ = g;
}

std::optional<Eigen::Vector2d> Patient::look_now(Nanoseconds now) const {
  if (!look_to_ || seconds_between(look_since_, now) > 3) return std::nullopt;
  const double k = 1 - std::exp(-std::max(0.0, seconds_between(look_since_, now)) / options_.pursuit_s);
  return look_from_ + (*look_to_ - look_from_) * k;
}

bool Patient::speaking(Nanoseconds now) const {
  return speech_now_ && seconds_between(speech_now_->start, now) < speech_now_->utterance.seconds();
}

void Patient::tick(Nanoseconds now) {
  if (speech_now_ && !speaking(now)) {
    PatientEvent done;
    done.kind = PatientEvent::Kind::response_finished;
    done.t = speech_now_->start + static_cast<Nanoseconds>(speech_now_->utterance.seconds() * 1e9);
    done.text = speech_now_->utterance.text;
    speech_now_.reset();
    publish(done);
  }
  // A drowsy patient answers late.
  const double closes_s = options_.stimulus_s + (effective(target_).consciousness == 1 ? options_.slow_s : 0.0);
  if (pending_ && seconds_between(pending_->first_down, now) >= closes_s) answer(*std::exchange(pending_, std::nullopt), now);
  std::erase_if(expressions_, [&](const Expression& x) { return seconds_between(x.start, now) > kAttack + x.hold_s + kRelease; });
  std::erase_if(blinks_, [&](const Blink& b) { return seconds_between(b.start, now) > 1; });
  std::erase_if(drags_, [&](const auto& d) { return d.second.released && seconds_between(d.second.released_at, now) > 8 * options_.spring_back_s; });
}

render::MorphWeights Patient::resting_now(Nanoseconds now) const {
  // The findings at rest, blended from where the face was to the new findings over blend_s.
  const double blend = switched_at_ < 0 ? 1.0 : (blend_now_s_ <= 0 ? 1.0 : smoothstep01(seconds_between(switched_at_, now) / blend_now_s_));
  render::MorphWeights w;
  add(w, from_rest_, 1 - blend);
  add(w, resting_weights(target_), blend);
  return w;
}

void Patient::add_life(render::MorphWeights& w, Nanoseconds now) const {
  const Findings f = effective(target_);
  const double t = static_cast<double>(now) / 1e9;
  // Roused, an obtunded patient's eyes open for a few seconds.
  if (roused_at_ >= 0 && seconds_between(roused_at_, now) < 4) {
    for (const char* lid : {"eyelid_upper_L", "eyelid_upper_R"}) w[lid] *= 0.25f;
  }
  // Blinks: the corneal ones, and about 15 a minute while awake (8 when drowsy), each lid as
  // far as its muscle closes it.
  const double reach_l = 0.5 + 0.5 * strength(f, Side::left).upper, reach_r = 0.5 + 0.5 * strength(f, Side::right).upper;
  double shut_l = 0, shut_r = 0;
  for (const Blink& b : blinks_) {
    const double k = blink_shape(seconds_between(b.start, now));
    shut_l = std::max(shut_l, k * b.left);
    shut_r = std::max(shut_r, k * b.right);
  }
  if (options_.idle_life && f.consciousness < 2) {
    const double period = f.consciousness == 1 ? 7.5 : 4.0;
    const auto k = static_cast<int64_t>(std::floor(t / period));
    for (int64_t j : {k - 1, k}) {
      const double shape = blink_shape(t - (static_cast<double>(j) + 0.8 * unit(options_.seed, j)) * period);
      shut_l = std::max(shut_l, shape * reach_l);
      shut_r = std::max(shut_r, shape * reach_r);
    }
  }
  if (options_.idle_life) {
    // Breathing, about 14 times a minute: the nostrils lift and the jaw drops a little on
    // each breath in (a quarter of a millimetre each, about a projector pixel).
    const double breath = 0.5 - 0.5 * std::cos(2 * 3.141592653589793 * t / 4.3);
    add(w, {{"nose_wrinkle", static_cast<float>(0.08 * breath)}, {"jaw_open", static_cast<float>(0.02 * breath)}}, 1.0);
  }
  if (options_.idle_life && f.consciousness < 2 && !look_now(now)) {
    // Small eye movements: a new fixation every 2 s, reached in a 60 ms saccade.
    constexpr double kFixation = 2.0, kSaccade = 0.06;
    const auto m = static_cast<int64_t>(std::floor(t / kFixation));
    const auto at = [&](int64_t i) {
      return Eigen::Vector2d(0.16 * (unit(options_.seed, 3 * i + 1) - 0.5), 0.1 * (unit(options_.seed, 3 * i + 2) - 0.5));
    };
    const double into = t - static_cast<double>(m) * kFixation;
    const Eigen::Vector2d g = at(m - 1) + (at(m) - at(m - 1)) * smoothstep01(into / kSaccade);
    add(w, {{"gaze_left", static_cast<float>(std::max(0.0, g.x()))}, {"gaze_right", static_cast<float>(std::max(0.0, -g.x()))},
            {"gaze_up", static_cast<float>(std::max(0.0, g.y()))}, {"gaze_down", static_cast<float>(std::max(0.0, -g.y()))}},
        1.0);
  }
  for (const auto& [lid, shut] : {std::pair{"eyelid_upper_L", shut_l}, std::pair{"eyelid_upper_R", shut_r}}) {
    if (shut > 0) w[lid] += static_cast<float>((1 - w[lid]) * shut);
  }
}

render::MorphWeights Patient::weights(Nanoseconds now) const {
  render::MorphWeights w = resting_now(now);
  // Actions: attack, hold, release.
  for (const Expression& x : expressions_) {
    const double t = seconds_between(x.start, now), hold = x.hold_s;
    const double k = t < kAttack ? smoothstep01(t / kAttack) : t < kAttack + hold ? 1.0 : 1 - smoothstep01((t - kAttack - hold) / kRelease);
    if (k > 0) add(w, x.full, k);
  }
  // Following a target: the eyes go where it is instead of their resting deviation.
  if (const auto look = look_now(now)) {
    for (const char* g : {"gaze_left", "gaze_right", "gaze_up", "gaze_down"}) w.erase(g);
    add(w, {{"gaze_left", static_cast<float>(std::max(0.0, look->x()))}, {"gaze_right", static_cast<float>(std::max(0.0, -look->x()))},
            {"gaze_up", static_cast<float>(std::max(0.0, look->y()))}, {"gaze_down", static_cast<float>(std::max(0.0, -look->y()))}},
        1.0);
  }
  add_life(w, now);
  // The mouth while speaking.
  if (speaking(now)) add(w, mouth_by_strength(mouth_at(speech_now_->utterance, seconds_between(speech_now_->start, now)), target_), 1.0);
  // Drags, springing back once released; an eye drag also opens a closed lid.
  std::map<std::string, float> lift;
  for (const auto& [id, d] : drags_) {
    const float k = d.released ? d.released_weight * static_cast<float>(std::exp(-seconds_between(d.released_at, now) / options_.spring_back_s)) : d.weight;
    w[d.morph] += k;
    if (d.lifts_lid) lift[d.lid] = std::max(lift[d.lid], k);
  }
  for (const auto& [lid, k] : lift) w[lid] *= 1 - k;
  for (auto& [name, value] : w) value = std::clamp(value, 0.0f, 1.0f);
  return w;
}

}  // namespace touchshell::patient
