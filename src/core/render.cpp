// Implemented by the simulator work; see core/render.hpp.
