# Evaluation metrics and baselines; RunDescriptors (the dataset -> observation -> descriptor path
# shared by `coral build-map` and `coral eval`) needs the dataset, elevation and net components.
set(CORAL_EVAL_SOURCES EvalJson.cpp OpenSet.cpp Protocol.cpp Recall.cpp PlotDraw.cpp RecallPlot.cpp ErrorHistogram.cpp LinePlot.cpp LatencyCdf.cpp MapOverview.cpp ScanContext.cpp)
set(CORAL_EVAL_DEPS coral_core coral_map nlohmann_json::nlohmann_json)
if(TARGET coral_dataset AND TARGET coral_elevation AND TARGET coral_net)
  list(APPEND CORAL_EVAL_SOURCES RunDescriptors.cpp PoseEval.cpp)
  list(APPEND CORAL_EVAL_DEPS coral_dataset coral_elevation coral_net coral_registration)
endif()
coral_add_library(coral_eval SOURCES ${CORAL_EVAL_SOURCES} PUBLIC_DEPS ${CORAL_EVAL_DEPS}
                  PRIVATE_DEPS PkgConfig::FLANN opencv_core opencv_imgproc opencv_imgcodecs)
