# The study (include/grandis/study/): the study file's parser and its errors, the sealed
# point files and their one reader, the scheduler running a tiny study again over damaged
# points, the report's aggregation on synthetic points of known laws.
if(TARGET grandis::study)
    grandis_add_test(test_study_file SOURCES test_study_file.cpp LIBS grandis::study LABELS study)
    grandis_add_test(test_study_points SOURCES test_point_file.cpp LIBS grandis::study LABELS study TIMEOUT 300)
    set_tests_properties(test_study_points PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
    grandis_add_test(test_study_report SOURCES test_report.cpp LIBS grandis::study LABELS study)
endif()
