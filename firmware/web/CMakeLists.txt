# firmware/web: the HTTP API and event stream inside touchshelld, and the panel's files.
# Part of the appliance layer: it reads the store, and asks the daemon (web::Appliance) for
# everything that runs.
touchshell_library(touchshell_web LAYER app
  SOURCES src/http.cpp src/http_front.cpp src/tls_identity.cpp src/auth.cpp src/request.cpp src/static_files.cpp src/event_stream.cpp src/settings.cpp src/server.cpp src/routes.cpp src/routes_training.cpp src/debrief_export.cpp
  PUBLIC_DEPS touchshell_core touchshell_store touchshell_patient nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::SODIUM PkgConfig::MICROHTTPD PkgConfig::GNUTLS Threads::Threads)
target_compile_definitions(touchshell_web PRIVATE TOUCHSHELL_SOURCE_WEB_DIR="${PROJECT_SOURCE_DIR}/web")
