# datasets/: the dataset format (reader, writer, recorder), estimates (run folders),
# importers (image sequences, EuRoC) and the offline accuracy evaluation.
linework_add_module(datasets
  SOURCES
    src/csv.cpp
    src/dataset.cpp
    src/estimates.cpp
    src/recorder.cpp
    src/evaluation.cpp
    src/import.cpp
    src/replay_hardware.cpp
  PUBLIC_DEPS linework::models
  PRIVATE_DEPS linework::calibration yaml-cpp opencv_core opencv_imgcodecs opencv_imgproc)
target_include_directories(linework_datasets PRIVATE ${PROJECT_SOURCE_DIR}/models/src)
