# Modules bottom to top; a module only links modules listed before it.
add_subdirectory(util)
add_subdirectory(geometry)
add_subdirectory(body)
add_subdirectory(camera)
add_subdirectory(image)
add_subdirectory(render)
add_subdirectory(io)
add_subdirectory(exe)
