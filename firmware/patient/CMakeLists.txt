# firmware/patient: the scenario: regions, modes and NIHSS findings, responses, speech with
# lip-sync, blendshape drivers. Uses the core, the device interfaces and rendering's content.
touchshell_library(touchshell_patient LAYER patient
  SOURCES src/regions.cpp src/findings.cpp src/speech.cpp src/lines.cpp src/exam.cpp src/patient.cpp src/case.cpp src/debrief.cpp
  PUBLIC_DEPS touchshell_core touchshell_render nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::ESPEAK_NG)
