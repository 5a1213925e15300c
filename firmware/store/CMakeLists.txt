# firmware/store: the appliance's sqlite store and its blobs. Part of the appliance layer.
touchshell_library(touchshell_store LAYER app
  SOURCES src/store.cpp
  PUBLIC_DEPS touchshell_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::SQLITE3 PkgConfig::SODIUM)
