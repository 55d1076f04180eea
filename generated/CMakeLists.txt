# The models whose kernels are committed here (see cmake/OssicleGeneratedModel.cmake).
add_generated_model(triple_pendulum MODEL ${PROJECT_SOURCE_DIR}/models/triple_pendulum.toml)
