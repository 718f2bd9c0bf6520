# The analysis package cardem (python/cardem; docs/analysis.md): a link in
# the build tree, build/python/cardem, that the tests put on PYTHONPATH, and
# installed beside the SDK where Debian's python3 finds it for /usr/local
# (PREFIX/lib/python3/dist-packages). It finds the built binaries beside
# itself: build/bin, PREFIX/bin (cardem/_bin.py).
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/python)
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/cardem ${PROJECT_BINARY_DIR}/python/cardem SYMBOLIC)
install(DIRECTORY cardem DESTINATION lib/python3/dist-packages PATTERN __pycache__ EXCLUDE)
