# SPDX-License-Identifier: BSD-3-Clause
hmcl_add_test(NAME test_e2e SOURCES test_e2e.cpp LIBS hmcl_apps hmcl_obs)
add_dependencies(test_e2e haptic-localize haptic-simulate haptic-eval)
hmcl_add_test(NAME test_live SOURCES test_live.cpp LIBS mrpt::system SERIAL)
add_dependencies(test_live haptic-localize robot-emulator hmcl_obs hmcl_hwdrivers)
