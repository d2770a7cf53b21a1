# The dashboard's page (`kneecosim dashboard`, app/dashboard_command.h): its own files and uPlot
# (npm, pinned in web/package-lock.json, installed by scripts/install-deps.sh with `npm ci`)
# are copied into ${PROJECT_BINARY_DIR}/web at build time, the folder the dashboard serves.
set(KNEECOSIM_WEB_OUT ${PROJECT_BINARY_DIR}/web)
set(page_files dashboard.html dashboard.js dashboard.css)
set(uplot_dist ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/uplot/dist)
set(sources)
set(outputs)
foreach(file ${page_files})
  list(APPEND sources ${CMAKE_CURRENT_SOURCE_DIR}/${file})
  list(APPEND outputs ${KNEECOSIM_WEB_OUT}/${file})
endforeach()
if(EXISTS ${uplot_dist}/uPlot.iife.min.js)
  foreach(file uPlot.iife.min.js uPlot.min.css)
    list(APPEND sources ${uplot_dist}/${file})
    list(APPEND outputs ${KNEECOSIM_WEB_OUT}/${file})
  endforeach()
else()
  message(WARNING "kneecosim dashboard: ${uplot_dist} is missing, the page will have no plots: "
                  "run `npm ci` in web/ (scripts/install-deps.sh does) and configure again.")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json)
add_custom_command(
  OUTPUT ${outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${KNEECOSIM_WEB_OUT}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${sources} ${KNEECOSIM_WEB_OUT}
  DEPENDS ${sources}
  COMMENT "Copying the dashboard's page and uPlot into ${KNEECOSIM_WEB_OUT}")
add_custom_target(kneecosim_web ALL DEPENDS ${outputs})
