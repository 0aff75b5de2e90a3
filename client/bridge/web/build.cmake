# cmake -DSRC=dir -DWORK=dir -DOUT=dir -DNPM=npm -P build.cmake: the page of lugre bridge. Copies
# the page's sources and lock file to WORK, installs uPlot, protobufjs and esbuild there with
# `npm ci`, bundles page.js (and its CSS) into OUT beside index.html. A failure (no network for
# npm, say) leaves OUT without index.html: the bridge then serves "page not built".
file(MAKE_DIRECTORY ${WORK} ${OUT})
foreach(f package.json package-lock.json page.js index.html)
  configure_file(${SRC}/${f} ${WORK}/${f} COPYONLY)
endforeach()
execute_process(COMMAND ${NPM} ci --no-audit --no-fund --loglevel=error
                WORKING_DIRECTORY ${WORK} RESULT_VARIABLE rc)
if(rc EQUAL 0)
  execute_process(COMMAND ${WORK}/node_modules/.bin/esbuild page.js --bundle --minify
                          --format=iife --log-level=warning --outfile=${OUT}/page.js
                  WORKING_DIRECTORY ${WORK} RESULT_VARIABLE rc)
endif()
if(rc EQUAL 0)
  configure_file(${WORK}/index.html ${OUT}/index.html COPYONLY)
else()
  file(REMOVE ${OUT}/index.html)
  message(WARNING "lugre bridge: the web page was not built (npm ci or esbuild failed: ${rc}); "
                  "the bridge will serve \"page not built\"")
endif()
