# cmake -DDEST=<dir> -P copy-models.cmake: copies dlib's face models from scripts/fetch-models.sh's
# cache (${MIRO_RL_CACHE:-${XDG_CACHE_HOME:-~/.cache}/miro_rl}/models) into DEST, where the vision
# node of a catkin devel or install space finds them. Downloads nothing: without the cache it only
# says how to fetch them.
set(files shape_predictor_5_face_landmarks.dat dlib_face_recognition_resnet_model_v1.dat LICENSE README)
if(NOT "$ENV{MIRO_RL_CACHE}" STREQUAL "")
  set(cache "$ENV{MIRO_RL_CACHE}")
elseif(NOT "$ENV{XDG_CACHE_HOME}" STREQUAL "")
  set(cache "$ENV{XDG_CACHE_HOME}/miro_rl")
else()
  set(cache "$ENV{HOME}/.cache/miro_rl")
endif()
foreach(f ${files})
  if(NOT EXISTS "${cache}/models/${f}")
    message(STATUS "miro_rl: no face models in ${cache}/models: run scripts/fetch-models.sh ${DEST} "
      "(or once without an argument, for the cache) before starting the vision node")
    return()
  endif()
endforeach()
file(MAKE_DIRECTORY "${DEST}")
foreach(f ${files})
  execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different "${cache}/models/${f}" "${DEST}/${f}"
    RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "miro_rl: cannot copy ${cache}/models/${f} to ${DEST}")
  endif()
endforeach()
