# Checks that host/'s parts include one way (docs/architecture.md): compiled
# against the train part's view of the tree, "core/..." is found and
# "report/..." is not.
#   cmake -DCXX=... -DVIEW=<build>/host/view/train -DOUT=<dir> -P include_rule.cmake
foreach(case allowed forbidden)
  if(case STREQUAL "allowed")
    set(header "core/errors.hpp")
  else()
    set(header "report/report.hpp")
  endif()
  file(WRITE "${OUT}/${case}.cpp" "#include \"${header}\"\nint main() { return 0; }\n")
  execute_process(COMMAND "${CXX}" -std=c++17 -fsyntax-only -I "${VIEW}" "${OUT}/${case}.cpp"
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(case STREQUAL "allowed" AND NOT rc EQUAL 0)
    message(FATAL_ERROR "train cannot include ${header}: ${err}")
  endif()
  if(case STREQUAL "forbidden")
    if(rc EQUAL 0)
      message(FATAL_ERROR "train can include ${header}: the views do not hold the rule")
    endif()
    if(NOT err MATCHES "No such file")
      message(FATAL_ERROR "including ${header} from train failed otherwise: ${err}")
    endif()
  endif()
endforeach()
message(STATUS "train includes core/ and not report/")
