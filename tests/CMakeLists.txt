find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per area; each test carries labels: quick (seconds, no data), full (shared data
# or heavier work), needs_display (a GLFW window under Xvfb), fault (killed processes, a full
# disk, an unwritable place: the tests named by FAULTS, a gtest filter, carry it instead).
function(lucent_test name)
  cmake_parse_arguments(T "" "LABEL;FAULTS" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main lucent_warnings lucent_sanitizers)
  target_compile_definitions(${name} PRIVATE LUCENT_TEST_DATA_DIR="${LUCENT_DATA_DIR}"
    LUCENT_BINARY="$<TARGET_FILE:lucent>")
  if(T_FAULTS)
    gtest_discover_tests(${name} TEST_FILTER "-${T_FAULTS}" PROPERTIES LABELS "${T_LABEL}" DISCOVERY_TIMEOUT 60)
    gtest_discover_tests(${name} TEST_FILTER "${T_FAULTS}" PROPERTIES LABELS fault DISCOVERY_TIMEOUT 60)
  else()
    gtest_discover_tests(${name} PROPERTIES LABELS "${T_LABEL}" DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

lucent_test(test_mesh_core LABEL quick SOURCES test_mesh_core.cpp LIBS lucent_core)
lucent_test(test_repair LABEL quick SOURCES test_repair.cpp LIBS lucent_core lucent_io lucent_print)
lucent_test(test_import_gltf LABEL quick SOURCES test_import_gltf.cpp LIBS lucent_io nlohmann_json::nlohmann_json)
lucent_test(test_import_assimp LABEL quick SOURCES test_import_assimp.cpp LIBS lucent_io)
lucent_test(test_image_io LABEL quick SOURCES test_image_io.cpp LIBS lucent_io)
lucent_test(test_memory LABEL quick SOURCES test_memory.cpp LIBS lucent_io lucent_bake lucent_print)
add_dependencies(test_memory lucent)
lucent_test(test_shared_meshes LABEL full SOURCES test_shared_meshes.cpp LIBS lucent_io)
lucent_test(test_gl_render LABEL quick SOURCES test_gl_render.cpp LIBS lucent_render)

# A window needs a display: run under xvfb-run (a private server per test).
add_executable(test_gl_window test_gl_window.cpp)
target_link_libraries(test_gl_window PRIVATE lucent_render OpenGL::OpenGL GTest::gtest GTest::gtest_main
  lucent_warnings lucent_sanitizers)
find_program(XVFB_RUN xvfb-run REQUIRED)
add_test(NAME GlWindow.OpensWithACoreContextAndPresents
  COMMAND ${XVFB_RUN} -a -s "-screen 0 640x480x24" $<TARGET_FILE:test_gl_window>)
set_tests_properties(GlWindow.OpensWithACoreContextAndPresents PROPERTIES LABELS needs_display)
lucent_test(test_cli LABEL quick FAULTS "Cli.RenderToAnUnwritablePlaceFailsCleanly:Cli.AFullDiskDuringABakeTexturesExportOrSetBuildLeavesWholeFilesOrNone" SOURCES test_cli.cpp LIBS lucent_io lucent_render nlohmann_json::nlohmann_json)
add_dependencies(test_cli lucent)
target_compile_definitions(test_cli PRIVATE LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
lucent_test(test_demo LABEL integration SOURCES test_demo.cpp LIBS lucent_io nlohmann_json::nlohmann_json)
add_dependencies(test_demo lucent)
target_compile_definitions(test_demo PRIVATE LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
lucent_test(test_stimulus_shader LABEL quick SOURCES test_stimulus_shader.cpp LIBS lucent_render)
lucent_test(test_shared_render LABEL full SOURCES test_shared_render.cpp LIBS lucent_render lucent_io)

# The viewer end to end: a window under Xvfb, keys from xdotool.
add_executable(test_view_e2e test_view_e2e.cpp)
target_link_libraries(test_view_e2e PRIVATE lucent_io GTest::gtest GTest::gtest_main lucent_warnings lucent_sanitizers)
target_compile_definitions(test_view_e2e PRIVATE LUCENT_TEST_DATA_DIR="${LUCENT_DATA_DIR}" LUCENT_BINARY="$<TARGET_FILE:lucent>")
add_dependencies(test_view_e2e lucent)
find_program(XDOTOOL xdotool REQUIRED)
add_test(NAME ViewE2E COMMAND ${XVFB_RUN} -a -s "-screen 0 1024x768x24" $<TARGET_FILE:test_view_e2e>)
set_tests_properties(ViewE2E PROPERTIES LABELS needs_display TIMEOUT 120)
lucent_test(test_stimulus_file LABEL quick SOURCES test_stimulus_file.cpp LIBS lucent_render)
target_compile_definitions(test_stimulus_file PRIVATE LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
lucent_test(test_experiment LABEL quick FAULTS "Store.AFullDatabaseIsReportedBeforeTheFirstTrial:StoreFaults.*" SOURCES test_experiment.cpp LIBS lucent_experiment SQLite::SQLite3)
target_compile_definitions(test_experiment PRIVATE LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
lucent_test(test_session_cli LABEL full FAULTS "SessionFaults.*" SOURCES test_session_cli.cpp LIBS lucent_experiment SQLite::SQLite3)
target_compile_definitions(test_session_cli PRIVATE LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_session_cli lucent)

# The session window under Xvfb, driven by xdotool.
add_executable(test_session_gui test_session_gui.cpp)
target_link_libraries(test_session_gui PRIVATE lucent_core lucent_io SQLite::SQLite3 nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main lucent_warnings
  lucent_sanitizers)
target_compile_definitions(test_session_gui PRIVATE LUCENT_TEST_DATA_DIR="${LUCENT_DATA_DIR}" LUCENT_BINARY="$<TARGET_FILE:lucent>")
add_dependencies(test_session_gui lucent)
target_compile_definitions(test_session_gui PRIVATE LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME SessionGui COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x800x24" $<TARGET_FILE:test_session_gui>)
set_tests_properties(SessionGui PROPERTIES LABELS needs_display TIMEOUT 180)
lucent_test(test_analysis LABEL quick SOURCES test_analysis.cpp LIBS lucent_analysis lucent_experiment)
lucent_test(test_design LABEL quick SOURCES test_design.cpp LIBS lucent_analysis lucent_experiment nlohmann_json::nlohmann_json)
target_compile_definitions(test_design PRIVATE LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
lucent_test(test_ao_integrator LABEL quick SOURCES test_ao_integrator.cpp LIBS lucent_bake)
lucent_test(test_atlas LABEL quick SOURCES test_atlas.cpp LIBS lucent_bake)
lucent_test(test_shared_bake LABEL full SOURCES test_shared_bake.cpp LIBS lucent_bake lucent_io)
lucent_test(test_pathtrace LABEL quick SOURCES test_pathtrace.cpp LIBS lucent_pathtrace lucent_textures lucent_render lucent_core)
target_compile_definitions(test_pathtrace PRIVATE LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
lucent_test(test_textures LABEL quick SOURCES test_textures.cpp LIBS lucent_textures lucent_bake lucent_render)
lucent_test(test_shared_textures LABEL full SOURCES test_shared_textures.cpp LIBS lucent_textures lucent_bake lucent_io)
lucent_test(test_export LABEL quick SOURCES test_export.cpp LIBS lucent_print lucent_bake lucent_io assimp::assimp nlohmann_json::nlohmann_json)
target_include_directories(test_export PRIVATE ${TINYGLTF_INCLUDE_DIR} ${STB_INCLUDE_DIR})
lucent_test(test_shared_export LABEL full SOURCES test_shared_export.cpp LIBS lucent_print lucent_bake lucent_io)
lucent_test(test_study LABEL quick SOURCES test_study.cpp LIBS lucent_study)
lucent_test(test_stimulus_set LABEL full SOURCES test_stimulus_set.cpp LIBS lucent_core nlohmann_json::nlohmann_json)
add_dependencies(test_stimulus_set lucent)
target_compile_definitions(test_stimulus_set PRIVATE LUCENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The application end to end under Xvfb, driven by xdotool.
add_executable(test_app_e2e test_app_e2e.cpp)
target_link_libraries(test_app_e2e PRIVATE lucent_core SQLite::SQLite3 nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main
  lucent_warnings lucent_sanitizers)
target_compile_definitions(test_app_e2e PRIVATE LUCENT_TEST_DATA_DIR="${LUCENT_DATA_DIR}" LUCENT_BINARY="$<TARGET_FILE:lucent>")
add_dependencies(test_app_e2e lucent)
add_test(NAME AppE2E COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x800x24" $<TARGET_FILE:test_app_e2e>)
set_tests_properties(AppE2E PROPERTIES LABELS needs_display TIMEOUT 600)

# The installed tree (cmake --install into a fresh prefix) run from an empty folder.
add_test(NAME InstallTree COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_COMMAND})
set_tests_properties(InstallTree PROPERTIES LABELS integration TIMEOUT 300)

# Every fuzz target's seeds and found crashes, through its entry point (tests/fuzz/).
add_subdirectory(fuzz)
