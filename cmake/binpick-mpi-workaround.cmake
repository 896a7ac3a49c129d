# Debian 12: VTK (loaded by PCL's config) links MPI::MPI_C without defining it. Define an
# empty stand-in when nobody found MPI, so that projects without MPI can use PCL.
if(NOT TARGET MPI::MPI_C)
  add_library(MPI::MPI_C INTERFACE IMPORTED)
endif()
