#pragma once
// What the patient's tests share: the default head and points on its skin (where a finger
// at face coordinates, x toward the patient's left, y up, mm, touches), findings with a left
// palsy, a weight that may be missing, and a recorder of the patient's events.

#include <Eigen/Core>

#include <string>
#include <vector>

#include "touchshell/patient/patient.h"
#include "touchshell/render/head_content.h"
#include "touchshell/render/head_generator.h"

namespace touchshell::patient::face {

inline const render::HeadContent& default_head() {
  static const render::HeadContent h = render::generate_default_head();
  return h;
}

// The skin's rest position nearest face coordinates (x, y).
inline Eigen::Vector3f skin_at(double x, double y) {
  const render::ContentPart& skin = default_head().parts.front();
  const render::FaceLayout& L = render::default_face_layout();
  const Eigen::Vector2f uv(static_cast<float>((x - L.x_min) / (L.x_max - L.x_min)), static_cast<float>((L.y_max - y) / (L.y_max - L.y_min)));
  size_t best = 0;
  for (size_t i = 0; i < skin.uvs.size(); ++i) {
    if ((skin.uvs[i] - uv).squaredNorm() < (skin.uvs[best] - uv).squaredNorm()) best = i;
  }
  return skin.positions[best];
}

// Neurological findings with a palsy of `grade` on the left.
inline Findings left_palsy(int grade, Palsy kind = Palsy::central) {
  Findings f;
  f.mode = Mode::neurological;
  f.affected = Side::left;
  f.facial_palsy = grade;
  f.palsy = kind;
  return f;
}

// A blendshape's weight, 0 when it is not there.
inline float weight(const render::MorphWeights& w, const std::string& name) {
  const auto i = w.find(name);
  return i == w.end() ? 0.0f : i->second;
}

using Events = std::vector<PatientEvent>;
inline Events of_kind(const Events& events, PatientEvent::Kind k) {
  Events out;
  for (const auto& e : events) {
    if (e.kind == k) out.push_back(e);
  }
  return out;
}

// The patient's events, as published on its bus.
struct Recorder {
  EventBus<PatientEvent> bus;
  Events events;
  Recorder() {
    bus.subscribe([this](const PatientEvent& e) { events.push_back(e); });
  }
  Events of(PatientEvent::Kind k) const { return of_kind(events, k); }
};

}  // namespace touchshell::patient::face
