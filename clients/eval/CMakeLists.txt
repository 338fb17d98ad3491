# pdr::eval: accuracy metrics and the evaluation over the shared recordings; pdr-eval prints them.
add_library(pdr_eval
  src/metrics.cpp
  src/lever_arm.cpp
  src/dataset.cpp
  src/evaluation.cpp
  src/summary.cpp
  src/report_markdown.cpp
  src/report_json.cpp
  src/cli.cpp
  src/plots.cpp
  src/steps_eval.cpp
  src/steps_report.cpp
)
add_library(pdr::eval ALIAS pdr_eval)
target_include_directories(pdr_eval PUBLIC include)
target_link_libraries(pdr_eval
  PUBLIC pdr::core
  PRIVATE pdr::proto pdr::plot pdr::sim nlohmann_json::nlohmann_json Threads::Threads)
# The fallback location of manifest.json when ../shared is not beside the current directory.
target_compile_definitions(pdr_eval PRIVATE PDR_DATASETS_DIR="${PDR_DATASETS_DIR}")

add_executable(pdr-eval main.cpp)
target_link_libraries(pdr-eval PRIVATE pdr::eval)
