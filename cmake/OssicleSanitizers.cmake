# OSSICLE_SANITIZE=address,undefined builds everything with those sanitizers (a separate
# build directory; the test suite must pass there too).
set(OSSICLE_SANITIZE "" CACHE STRING "Comma-separated sanitizers, e.g. address,undefined")
if(OSSICLE_SANITIZE)
  add_compile_options(-fsanitize=${OSSICLE_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${OSSICLE_SANITIZE})
endif()
