# The analysis package cardem (python/cardem; docs/analysis.md): a link in
# the build tree, build/python/cardem, that the tests put on PYTHONPATH, and
# installed beside the SDK where Debian's python3 finds it for /usr/local
# (PREFIX/lib/python3/dist-packages). It finds the built binaries beside
# itself: build/bin, PREFIX/bin (cardem/_bin.py).
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/python)
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/cardem ${PROJECT_BINARY_DIR}/python/cardem SYMBOLIC)
install(DIRECTORY cardem DESTINATION lib/python3/dist-packages PATTERN __pycache__ EXCLUDE)
# cardem-modelgen, the model generator's command (python3 -m cardem.modelgen; docs/model-format.md): in build/bin
# for the build tree's package, and in PREFIX/bin for the installed one.
file(WRITE ${PROJECT_BINARY_DIR}/bin/cardem-modelgen
     "#!/bin/sh\n# cardem-modelgen of the build tree (python/CMakeLists.txt)\n"
     "PYTHONPATH=\"${PROJECT_BINARY_DIR}/python\${PYTHONPATH:+:\$PYTHONPATH}\" exec /usr/bin/python3 -m cardem.modelgen \"\$@\"\n")
file(CHMOD ${PROJECT_BINARY_DIR}/bin/cardem-modelgen PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ
     GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
file(WRITE ${PROJECT_BINARY_DIR}/python/cardem-modelgen.installed
     "#!/bin/sh\n# cardem-modelgen, installed (python/CMakeLists.txt): the package beside PREFIX/bin\n"
     "here=$(dirname \"$(readlink -f \"$0\")\")\n"
     "PYTHONPATH=\"$here/../lib/python3/dist-packages\${PYTHONPATH:+:\$PYTHONPATH}\" exec /usr/bin/python3 -m cardem.modelgen \"\$@\"\n")
install(PROGRAMS ${PROJECT_BINARY_DIR}/python/cardem-modelgen.installed DESTINATION bin RENAME cardem-modelgen)
