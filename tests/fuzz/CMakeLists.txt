# The parsers Lucent runs on strangers' files, one libFuzzer target each. With LUCENT_FUZZ (the
# `fuzz` preset, clang) each becomes fuzz_NAME, libFuzzer's main with ASan and UBSan; in every
# other build fuzz_replay_NAME runs the same entry point over the seeds (the shipped files of that
# kind and tests/fuzz/seeds/NAME) and the crashes fuzzing found (tests/fuzz/regressions/NAME).
set(LUCENT_FUZZ_TARGETS
  protocol:lucent_experiment
  stimulus:lucent_render
  set:lucent_study
  responses:lucent_experiment
  gltf:lucent_io
  mesh:lucent_io
  image:lucent_io+lucent_render)

# The shipped files each target starts from.
set(FUZZ_SHIPPED_protocol "${PROJECT_SOURCE_DIR}/protocols")
set(FUZZ_SHIPPED_stimulus "${PROJECT_SOURCE_DIR}/stimuli/examples")
set(FUZZ_SHIPPED_set "${PROJECT_SOURCE_DIR}/stimuli/default.toml;${PROJECT_SOURCE_DIR}/stimuli/printed-texture-study.toml")

foreach(entry ${LUCENT_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 name)
  list(SUBLIST parts 1 -1 libs)
  string(REPLACE "+" ";" libs "${libs}")
  if(LUCENT_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE ${libs} lucent_sanitizers)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_replay_${name} replay_main.cpp fuzz_${name}.cpp)
    target_link_libraries(fuzz_replay_${name} PRIVATE ${libs} lucent_warnings lucent_sanitizers)
    set(inputs "${CMAKE_CURRENT_SOURCE_DIR}/seeds/${name}" "${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}")
    foreach(f ${FUZZ_SHIPPED_${name}})
      list(APPEND inputs "${f}")
    endforeach()
    add_test(NAME FuzzRegressions.${name} COMMAND fuzz_replay_${name} ${inputs})
    set_tests_properties(FuzzRegressions.${name} PROPERTIES LABELS quick)
  endif()
endforeach()
