# check_layers.cmake — the include-layer rule of docs/architecture.md, checked on the sources.
#
#   cmake -DSOURCE_DIR=<repository root> -P cmake/check_layers.cmake
#
# Every file under src/<layer>/ may include, in quotes, only headers of its own layer or of a
# layer it depends on: the public headers include/siloflow/<name>.h (each belongs to the layer
# named in SF_PUBLIC_HEADERS below) and the internal headers src/<layer>/<name>.h. Public
# headers may include only other public headers (of allowed layers) and standard C headers:
# no internal header, no third-party type. A header that is not in the table is an error
# (add it to its layer). Prints every violation and fails when there is one.

set(SF_LAYER_DEPS
    "core:"
    "io:core"
    "grid:core"
    "geometry:core,io,grid"
    "continuum:core,io,grid,geometry"
    "discrete:core,io,grid,geometry"
    "analysis:core,grid,geometry,continuum,discrete"
    "run:core,io,grid,geometry,continuum,discrete,analysis"
    "campaign:core,io,grid,geometry,continuum,discrete,analysis,run"
    "cli:core,io,grid,geometry,continuum,discrete,analysis,run,campaign")
set(SF_PUBLIC_HEADERS
    "core:arena,assert,case,hash,init,log,rng,status,table,types"
    "io:checkpoint,csv,figure,vtk"
    "grid:multigrid,stag"
    "geometry:geometry,shapes3d"
    "continuum:continuum,stag_step,stag_flow,vof"
    "discrete:contact,contact3d,discrete,silo_discrete,sphere_silo,spheres"
    "analysis:coarse_grain,coarse_grain3d,diagnostics,fit,predict,steady,streamline"
    "umbrella:siloflow")
set(SF_STD_HEADERS assert complex ctype errno fenv float inttypes limits locale math setjmp signal
                   stdalign stdarg stdatomic stdbool stddef stdint stdio stdlib stdnoreturn string
                   tgmath threads time uchar wchar wctype)

if(NOT SOURCE_DIR)
  message(FATAL_ERROR "check_layers: pass -DSOURCE_DIR=<repository root>")
endif()

foreach(entry IN LISTS SF_PUBLIC_HEADERS)
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 layer)
  list(GET parts 1 names)
  string(REPLACE "," ";" names "${names}")
  foreach(name IN LISTS names)
    set(public_layer_${name} ${layer})
  endforeach()
endforeach()
set(layers "")
foreach(entry IN LISTS SF_LAYER_DEPS)
  string(FIND "${entry}" ":" colon)
  string(SUBSTRING "${entry}" 0 ${colon} layer)
  math(EXPR after "${colon} + 1")
  string(SUBSTRING "${entry}" ${after} -1 deps)
  string(REPLACE "," ";" deps "${deps}")
  set(allowed_${layer} ${layer} ${deps})
  list(APPEND layers ${layer})
endforeach()

set(violations 0)
macro(violation text)
  message("layers: ${text}")
  math(EXPR violations "${violations} + 1")
endmacro()

# Checks the quoted and angled includes of file f, which belongs to layer `layer`.
function(check_file f layer is_public)
  file(STRINGS "${f}" lines REGEX "^[ \t]*#[ \t]*include")
  file(RELATIVE_PATH rel "${SOURCE_DIR}" "${f}")
  set(count 0)
  foreach(line IN LISTS lines)
    if(line MATCHES "#[ \t]*include[ \t]*\"([^\"]+)\"")
      set(inc "${CMAKE_MATCH_1}")
      if(inc MATCHES "^siloflow/([a-z_0-9]+)\\.h$")
        set(name "${CMAKE_MATCH_1}")
        if(NOT DEFINED public_layer_${name})
          message("layers: ${rel}: ${inc} is a public header of no layer (add it to cmake/check_layers.cmake)")
          math(EXPR count "${count} + 1")
          continue()
        endif()
        set(target "${public_layer_${name}}")
      elseif(inc MATCHES "^([a-z_]+)/[a-z_0-9]+\\.h$")
        set(target "${CMAKE_MATCH_1}")
        if(is_public)
          message("layers: ${rel}: a public header includes the internal header ${inc}")
          math(EXPR count "${count} + 1")
          continue()
        endif()
      else()
        if(NOT f MATCHES "/src/" OR is_public)
          message("layers: ${rel}: include \"${inc}\" is neither siloflow/NAME.h nor LAYER/NAME.h")
          math(EXPR count "${count} + 1")
        endif()
        continue()
      endif()
      list(FIND allowed_${layer} "${target}" found)
      if(found LESS 0)
        message("layers: ${rel} (layer ${layer}) includes ${inc} (layer ${target}), which ${layer} may not use")
        math(EXPR count "${count} + 1")
      endif()
    elseif(is_public AND line MATCHES "#[ \t]*include[ \t]*<([^>]+)\\.h>")
      list(FIND SF_STD_HEADERS "${CMAKE_MATCH_1}" found)
      if(found LESS 0)
        message("layers: ${rel}: a public header includes <${CMAKE_MATCH_1}.h>, not a standard C header (no third-party types in public headers)")
        math(EXPR count "${count} + 1")
      endif()
    endif()
  endforeach()
  set(file_violations ${count} PARENT_SCOPE)
endfunction()

set(checked 0)
file(GLOB public_headers "${SOURCE_DIR}/include/siloflow/*.h")
foreach(h IN LISTS public_headers)
  get_filename_component(name "${h}" NAME_WE)
  if(NOT DEFINED public_layer_${name})
    violation("include/siloflow/${name}.h belongs to no layer (add it to cmake/check_layers.cmake)")
    continue()
  endif()
  set(layer "${public_layer_${name}}")
  if(layer STREQUAL "umbrella")
    set(allowed_umbrella ${layers})
  endif()
  check_file("${h}" "${layer}" TRUE)
  math(EXPR violations "${violations} + ${file_violations}")
  math(EXPR checked "${checked} + 1")
endforeach()
file(GLOB layer_dirs LIST_DIRECTORIES true "${SOURCE_DIR}/src/*")
foreach(dir IN LISTS layer_dirs)
  if(NOT IS_DIRECTORY "${dir}")
    continue()
  endif()
  get_filename_component(layer "${dir}" NAME)
  if(NOT DEFINED allowed_${layer})
    violation("src/${layer}/ is not a layer (add it to SF_LAYER_DEPS in cmake/check_layers.cmake)")
    continue()
  endif()
  file(GLOB_RECURSE sources "${dir}/*.c" "${dir}/*.h")
  foreach(f IN LISTS sources)
    check_file("${f}" "${layer}" FALSE)
    math(EXPR violations "${violations} + ${file_violations}")
    math(EXPR checked "${checked} + 1")
  endforeach()
endforeach()

# The umbrella header includes every public header.
if(EXISTS "${SOURCE_DIR}/include/siloflow/siloflow.h")
  file(READ "${SOURCE_DIR}/include/siloflow/siloflow.h" umbrella)
  foreach(h IN LISTS public_headers)
    get_filename_component(name "${h}" NAME_WE)
    if(NOT name STREQUAL "siloflow" AND NOT umbrella MATCHES "#include \"siloflow/${name}\\.h\"")
      violation("include/siloflow/siloflow.h does not include siloflow/${name}.h")
    endif()
  endforeach()
endif()

if(checked EQUAL 0)
  message(FATAL_ERROR "layers: no file checked under ${SOURCE_DIR}")
endif()
if(violations GREATER 0)
  message(FATAL_ERROR "layers: ${violations} include(s) break the layer order (${checked} files checked)")
endif()
message("layers: ${checked} files follow the layer order")
