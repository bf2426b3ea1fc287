# Why libpng and not OpenCV's imgcodecs: see include/mapalign/image_io.h.
find_package(PNG REQUIRED)
# libjpeg(-turbo) for plans saved as JPEG (scans, exports); like libpng, a small C library.
find_package(JPEG REQUIRED)

add_library(mapalign_core STATIC src/core.cpp src/options.cpp src/image_io.cpp)
target_include_directories(mapalign_core PUBLIC include)
target_link_libraries(mapalign_core PUBLIC mapalign_proto PRIVATE PNG::PNG JPEG::JPEG)
