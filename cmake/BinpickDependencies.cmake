# Every dependency comes from a Debian 12 package (scripts/debian-packages.txt).
# PCL: Debian 12's PCL config loads VTK, whose VTK::mpi target names MPI::MPI_C in its link
# interface without finding MPI; CMake then refuses to generate. binpick uses no MPI, so an
# empty stand-in target (defined in binpick-mpi-workaround.cmake, also installed for
# consumers) satisfies it. Link PCL's component targets (pcl_common, ...), not
# ${PCL_LIBRARIES}, which would drag all of VTK into every link.
include(${CMAKE_CURRENT_LIST_DIR}/binpick-mpi-workaround.cmake)
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PCL 1.12 REQUIRED COMPONENTS common io features filters search kdtree segmentation sample_consensus registration recognition)
# FLANN (descriptor matching) is used through its headers, which call LZ4 directly.
find_package(flann 1.9 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)  # SRDF files (urdfdom reads URDFs with it too)
find_package(assimp 5 REQUIRED)
find_package(embree 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# OpenCV: drawing the pictures (imgproc; binpick writes the PNG itself, with zlib) and the
# grasp discriminator's classifiers (ml). imgcodecs: the tests read the pictures back.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs ml)
find_package(ZLIB REQUIRED)
# Robot model (urdfdom -> KDL chains, FCL collision) and the view planner's occupancy map.
find_package(urdfdom REQUIRED)
find_package(orocos_kdl 1.4 REQUIRED)
find_package(fcl 0.6 REQUIRED)
find_package(octomap 1.9 REQUIRED)
find_package(CLI11 2 REQUIRED)
if(BINPICK_WITH_SIM)
  find_package(mujoco 2.2 REQUIRED)
endif()
if(BINPICK_WITH_PYTHON)
  # The system's Python, for which Debian's python3-numpy and python3-pytest are installed,
  # rather than one found first on PATH (pyenv, a virtualenv); -DPython3_EXECUTABLE= chooses.
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)  # pybind11 finds Python with CMake's FindPython, as above
  find_package(pybind11 2.6 CONFIG REQUIRED)
endif()
