file(GLOB FIELD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(qr_field STATIC ${FIELD_SOURCES})
target_include_directories(qr_field PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qr_field PUBLIC OpenMeshCore Eigen3::Eigen cholmod_support nlohmann_json::nlohmann_json
                      PRIVATE CGAL::CGAL)
