# Pixel masks, bright-star discs and the masked fraction of a source's aperture (AnaCal's anacal.mask).
anacal_core_library(mask DEPS anacal::core anacal::io)
