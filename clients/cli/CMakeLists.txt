# pdr::cli: command-line reading shared by the client tools (usage errors, whole-text number
# parsing, the --opt VALUE / --opt=VALUE scan), so that every tool reads options alike.
add_library(pdr_cli src/arguments.cpp)
add_library(pdr::cli ALIAS pdr_cli)
target_include_directories(pdr_cli PUBLIC include)
