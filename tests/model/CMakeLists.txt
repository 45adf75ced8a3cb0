driftwatch_add_test(model_tests SOURCES test_closed_forms.cpp test_eq8.cpp test_psd_inverse.cpp test_poly_order.cpp
                    test_sampled_psd.cpp
                    LIBS driftwatch_model driftwatch_psd)
driftwatch_add_test(model_mc_tests SOURCES test_monte_carlo.cpp LIBS driftwatch_model driftwatch_sim)
driftwatch_add_test(modelio_tests SOURCES test_model_file.cpp LIBS driftwatch_modelio)
