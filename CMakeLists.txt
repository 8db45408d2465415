# miro_rl as a catkin package: `catkin_make` (or `catkin build`) of a workspace whose src/ holds this
# repository as miro_rl and its three message packages beside it:
#
#   ln -s /path/to/miro_rl src/miro_rl
#   ln -s /path/to/miro_rl/msg/miro_rl_msgs src/miro_rl_msgs
#   ln -s /path/to/miro_rl/msg/miro2_msg src/miro2_msg     # not where the MiRo MDK is installed
#   ln -s /path/to/miro_rl/msg/hri_msgs src/hri_msgs       # not where ROS4HRI's hri_msgs is installed
#
# (catkin stops looking for packages at the first package.xml, so it never sees msg/*/ inside this
# one by itself.) The Rust nodes are built by cargo, called from here, and copied to
# devel/lib/miro_rl/ (install/lib/miro_rl/ with `catkin_make install`), where rosrun and roslaunch
# find them. cargo's target folder: $CARGO_TARGET_DIR when set (a relative one is taken from this
# folder, as scripts/build.sh does), else cargo/ in this package's build folder. MIRO_RL_CARGO_ENV
# (a CMake list of VAR=VALUE) adds variables to cargo's environment, e.g. to let cargo reuse a build
# made in another environment.
cmake_minimum_required(VERSION 3.0.2)
project(miro_rl)

find_package(catkin REQUIRED)
catkin_package()

find_program(MIRO_RL_CARGO cargo HINTS "$ENV{CARGO_HOME}/bin" "$ENV{HOME}/.cargo/bin")
if(NOT MIRO_RL_CARGO)
  message(FATAL_ERROR "miro_rl: cargo not found (install a Rust toolchain, e.g. with rustup)")
endif()

# The repository itself, also when src/miro_rl is a folder of links to its parts (the same paths
# as scripts/build.sh's, so cargo reuses that build instead of rebuilding everything).
get_filename_component(_repo "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml" REALPATH)
get_filename_component(_repo "${_repo}" DIRECTORY)
if(NOT "$ENV{CARGO_TARGET_DIR}" STREQUAL "")
  get_filename_component(_target "$ENV{CARGO_TARGET_DIR}" ABSOLUTE BASE_DIR "${_repo}")
else()
  set(_target "${CMAKE_CURRENT_BINARY_DIR}/cargo")
endif()
set(MIRO_RL_CARGO_TARGET_DIR "${_target}" CACHE PATH "cargo's target folder for the miro_rl nodes")
set(MIRO_RL_CARGO_ENV "" CACHE STRING "extra VAR=VALUE entries (a CMake list) for cargo's environment")
message(STATUS "miro_rl: cargo ${MIRO_RL_CARGO}, target folder ${MIRO_RL_CARGO_TARGET_DIR}")

set(MIRO_RL_NODES battery_learner engagement_learner miro_bridge mock_miro hearing vision mock_cameras)
set(_release "${MIRO_RL_CARGO_TARGET_DIR}/release")
set(_bin "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}")
set(_copy)
foreach(node ${MIRO_RL_NODES})
  list(APPEND _copy COMMAND ${CMAKE_COMMAND} -E copy_if_different "${_release}/${node}" "${_bin}/${node}")
endforeach()

# The same cargo command as scripts/build.sh (so a release build it made is reused as it is).
# cargo decides what is stale, so this target always runs it; with nothing to do it takes a second.
add_custom_target(miro_rl_cargo ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory "${_bin}" "${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_BIN_DESTINATION}"
  COMMAND ${CMAKE_COMMAND} -E env "CARGO_TARGET_DIR=${MIRO_RL_CARGO_TARGET_DIR}" ${MIRO_RL_CARGO_ENV}
          "${MIRO_RL_CARGO}" build --release --locked -p miro_rl_nodes -p miro_rl_cli --bins
  ${_copy}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different "${_release}/miro-rl"
          "${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_BIN_DESTINATION}/miro-rl"
  # dlib's face models, where the vision node looks first in a catkin prefix
  # (share/miro_rl/models), from scripts/fetch-models.sh's cache; nothing is downloaded here.
  COMMAND ${CMAKE_COMMAND} "-DDEST=${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}/models"
          -P "${_repo}/cmake/copy-models.cmake"
  WORKING_DIRECTORY "${_repo}"
  COMMENT "miro_rl: cargo build --release (nodes and the miro-rl CLI)"
  VERBATIM USES_TERMINAL)

foreach(node ${MIRO_RL_NODES})
  install(PROGRAMS "${_release}/${node}" DESTINATION "${CATKIN_PACKAGE_BIN_DESTINATION}")
endforeach()
install(PROGRAMS "${_release}/miro-rl" DESTINATION "${CATKIN_GLOBAL_BIN_DESTINATION}")
install(DIRECTORY launch config tests DESTINATION "${CATKIN_PACKAGE_SHARE_DESTINATION}" USE_SOURCE_PERMISSIONS)
install(DIRECTORY "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}/models"
        DESTINATION "${CATKIN_PACKAGE_SHARE_DESTINATION}" OPTIONAL)
