# The anacald core: plain C++ libraries, one per concern, none of which depends on gRPC.
add_subdirectory(common)
add_subdirectory(io)
add_subdirectory(config)
add_subdirectory(psf)
add_subdirectory(fpfs)
add_subdirectory(cosmology)
add_subdirectory(lensing)
add_subdirectory(pipeline)
