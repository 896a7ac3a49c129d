# Every dependency comes from a Debian 12 package (scripts/debian-packages.txt).
# PCL: Debian 12's PCL config finds VTK, whose VTK::mpi target links MPI::MPI_C without
# finding MPI itself; find MPI first so that target exists. Link PCL's component targets
# (pcl_common, pcl_io), not ${PCL_LIBRARIES}, which would drag all of VTK into every link.
find_package(MPI QUIET COMPONENTS C)
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PCL 1.12 REQUIRED COMPONENTS common io)
find_package(assimp 5 REQUIRED)
find_package(embree 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 2 REQUIRED)
if(BINPICK_WITH_SIM)
  find_package(mujoco 2.2 REQUIRED)
endif()
