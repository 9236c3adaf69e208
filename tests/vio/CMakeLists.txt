# tests/vio: the VIO filter (daemon/vio).
kestrel_test(kestrel_vio_test
  SOURCES bearing_test.cc prediction_test.cc vio_options_test.cc image_test.cc photometric_test.cc
    vio_filter_test.cc vio_management_test.cc
  DEPS kestrel_vio kestrel_math kestrel_camera
  LABELS vio)

# The scale on a synthetic translation: the regression tests of the moving flights' scale error
# (daemon/vio/README.md, "Scale"); ~8 s.
kestrel_test(kestrel_vio_scale_test
  SOURCES vio_scale_test.cc
  DEPS kestrel_vio kestrel_math kestrel_camera
  LABELS vio)

if(TARGET kestrel_dataset)
  kestrel_test(kestrel_vio_euroc_test
    SOURCES euroc_test.cc
    DEPS kestrel_vio kestrel_dataset
    LABELS vio)
endif()

# The issue's simulated flights (tests/vio/sim_flight.h): kestrel-sim --export-euroc writes each
# seeded flight into the build tree once per test run (a ctest fixture), the test replays it
# through daemon/vi_sensor into the filter, and the cleanup removes the folder (~0.5 GB per
# simulated minute). One test program per flight (group), so each requires only its own exports.
if(TARGET kestrel_dataset AND TARGET kestrel_vi_sensor AND TARGET kestrel_kalibr AND TARGET kestrel-sim)
  set(vio_sim_dir ${CMAKE_CURRENT_BINARY_DIR}/vio_sim)
  # vio_sim_export(<folder> <scenario> <seed> <duration s, 0: the scenario's> <fixture>)
  # (several exports may set up one fixture)
  function(vio_sim_export folder scenario seed duration fixture)
    add_test(NAME vio_sim_export_${folder}
      COMMAND $<TARGET_FILE:kestrel-sim> --scenario ${PROJECT_SOURCE_DIR}/sim/scenarios/${scenario}.yaml
        --seed ${seed} --duration ${duration} --export-euroc ${vio_sim_dir}/${folder})
    add_test(NAME vio_sim_clean_${folder} COMMAND ${CMAKE_COMMAND} -E rm -rf ${vio_sim_dir}/${folder})
    set_tests_properties(vio_sim_export_${folder} PROPERTIES
      FIXTURES_SETUP vio_sim_${fixture} TIMEOUT 900 LABELS vio)
    set_tests_properties(vio_sim_clean_${folder} PROPERTIES
      FIXTURES_CLEANUP vio_sim_${fixture} LABELS vio)
  endfunction()
  # vio_sim_test(<name> [fixture])
  function(vio_sim_test name)
    set(props)
    if(ARGN)
      set(props PROPERTIES FIXTURES_REQUIRED vio_sim_${ARGN})
    endif()
    kestrel_test(kestrel_vio_sim_${name}_test
      SOURCES sim_${name}_test.cc
      DEPS kestrel_vio kestrel_vi_sensor kestrel_kalibr kestrel_dataset kestrel_time
      LABELS vio TIMEOUT 900 ${props})
    target_compile_definitions(kestrel_vio_sim_${name}_test PRIVATE
      KESTREL_VIO_SIM_DIR="${vio_sim_dir}")
  endfunction()
  vio_sim_export(hover_60s hover_60s 1 0 hover_60s)
  vio_sim_test(hover_60s hover_60s)
  # The gentle trajectory's Monte-Carlo NEES (4 seeds x 12 s, ~10 s CPU and 92 MB per export).
  foreach(seed 1 2 3 4)
    vio_sim_export(gentle_seed${seed} trajectory_gentle ${seed} 12 gentle)
  endforeach()
  vio_sim_test(nees gentle)
  # The square's exports (459 s, 13768 images, 3.5 GB, ~4.5 min CPU each; three seeds) are too long
  # for the suite: they run only with -DKESTREL_VIO_SIM_MOVING=ON; without them the tests skip.
  option(KESTREL_VIO_SIM_MOVING "export the VIO's square flights (drift, Monte-Carlo NEES) in the tests" OFF)
  if(KESTREL_VIO_SIM_MOVING)
    vio_sim_export(square_180m square_180m 1 0 square_180m)
    foreach(seed 2 3)
      vio_sim_export(square_180m_seed${seed} square_180m ${seed} 0 square_180m)
    endforeach()
    vio_sim_test(square_180m square_180m)
  else()
    vio_sim_test(square_180m)
  endif()
endif()
