# The documentation's checks (tests/docs/README.md):
#   docs_tour            the README's tour, run as written against a real server
#   docs_links           every relative link of the README and docs/ resolves
#   docs_process_notes   no issue numbers in the code and docs, no dates of work in the README
#   docs_accuracy_tables the accuracy tables of README.md and docs/accuracy.md equal what
#                        pdr-eval and pdr-track print today (skipped without the shared datasets)
find_program(PDR_BASH bash)
find_program(PDR_CURL curl)
if(PDR_BASH AND PDR_CURL AND TARGET pdr-server AND TARGET pdr-replay AND TARGET pdr-track)
  add_test(NAME docs_tour
    COMMAND ${PDR_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/tour_test.sh ${PROJECT_SOURCE_DIR}
            $<TARGET_FILE_DIR:pdr-server> $<TARGET_FILE_DIR:pdr-replay> $<TARGET_FILE_DIR:pdr-track>)
  set_tests_properties(docs_tour PROPERTIES TIMEOUT 120)
endif()
if(PDR_BASH AND TARGET pdr-eval AND TARGET pdr-track)
  add_test(NAME docs_accuracy_tables
    COMMAND ${PDR_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/accuracy-tables.sh check ${PROJECT_BINARY_DIR}
            ${PDR_DATASETS_DIR})
  set_tests_properties(docs_accuracy_tables PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
if(PDR_BASH)
  add_test(NAME docs_links COMMAND ${PDR_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/links_test.sh ${PROJECT_SOURCE_DIR})
  add_test(NAME docs_process_notes
    COMMAND ${PDR_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/process_notes_test.sh ${PROJECT_SOURCE_DIR})
endif()
