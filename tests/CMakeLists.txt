# One Catch2 executable per stage: tests/<stage>/*.cpp -> test_<stage>, registered with CTest.
# Tests read their meshes from data/ through QR_DATA_DIR.
add_library(qr_catch_main STATIC catch_main.cpp)
target_link_libraries(qr_catch_main PUBLIC Catch2::Catch2)
target_compile_definitions(qr_catch_main PUBLIC QR_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                           QR_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}" QR_BUILD_DIR="${CMAKE_BINARY_DIR}")
target_include_directories(qr_catch_main PUBLIC ${PROJECT_SOURCE_DIR})
include(Catch)
foreach(stage field param remesh tools)
  file(GLOB stage_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/*.cpp)
  if(stage_sources AND TARGET qr_${stage} OR stage_sources AND stage STREQUAL "tools")
    add_executable(test_${stage} ${stage_sources})
    set_target_properties(test_${stage} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    target_link_libraries(test_${stage} PRIVATE qr_catch_main)
    # Each stage's tests link that stage's library only (it brings its own dependencies).
    if(TARGET qr_${stage})
      target_link_libraries(test_${stage} PRIVATE qr_${stage})
    else()
      target_link_libraries(test_${stage} PRIVATE qr_field)
    endif()
    catch_discover_tests(test_${stage} TEST_PREFIX "${stage}: ")
  endif()
endforeach()
# test_tools runs the built programs.
if(TARGET test_tools AND TARGET nsymfield)
  add_dependencies(test_tools nsymfield)
endif()
