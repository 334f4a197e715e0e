// Implemented by the I/O work; see io/mesh_io.hpp, io/image_io.hpp, io/bop.hpp.
