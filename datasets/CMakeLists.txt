# datasets/: the dataset format (reader, writer); replay, importers and evaluation later.
linework_add_module(datasets
  SOURCES
    src/csv.cpp
    src/dataset.cpp
  PUBLIC_DEPS linework::models
  PRIVATE_DEPS yaml-cpp opencv_core opencv_imgcodecs opencv_imgproc)
target_include_directories(linework_datasets PRIVATE ${PROJECT_SOURCE_DIR}/models/src)
