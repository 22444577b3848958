find_package(GTest REQUIRED)
add_executable(test_crystal_bond test_core.cpp test_volumetric.cpp test_slip.cpp test_slip_lattice.cpp test_failure.cpp test_state.cpp test_grain_boundary.cpp test_creep.cpp test_energy.cpp test_reform_neighbours.cpp)
target_link_libraries(test_crystal_bond PRIVATE crystal_bond GTest::gtest GTest::gtest_main)
# the slip-system test reads data/reference.toml
target_compile_definitions(test_crystal_bond PRIVATE CRYSTAL_DEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(test_crystal_bond)

# micro-benchmark of the core (figures, not a test): build/tests/core/bench_core
add_executable(bench_core ${CMAKE_SOURCE_DIR}/tests/bench/bench_core.cpp)
target_link_libraries(bench_core PRIVATE crystal_bond)

# the creep clock's arithmetic (crystal_bond/creep_clock.hpp, issue 10), shared by the YADE and
# LIGGGHTS adapters: its own executable (a self-contained block, so branches that add test files
# to test_crystal_bond do not collide on one line)
add_executable(test_creep_clock test_creep_clock.cpp)
target_link_libraries(test_creep_clock PRIVATE crystal_bond GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_creep_clock)

# the Lanczos time-step estimate (crystal_bond/timestep.hpp; issue 11 item 4)
add_executable(test_timestep test_timestep.cpp)
target_link_libraries(test_timestep PRIVATE crystal_bond GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_timestep)

# the scalar bond evaluation (crystal_bond/bond.hpp, issue 11 item 6) against the Eigen
# expressions it replaced, bit for bit: with Eigen's packets (as LIGGGHTS and the other core
# tests compile it) and without (as the YADE plugin compiles it: EIGEN_DONT_VECTORIZE)
add_executable(test_bond_eval test_bond_eval.cpp)
target_link_libraries(test_bond_eval PRIVATE crystal_bond GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_bond_eval)
add_executable(test_bond_eval_novec test_bond_eval.cpp)
target_compile_definitions(test_bond_eval_novec PRIVATE EIGEN_DONT_VECTORIZE EIGEN_DONT_ALIGN)
target_link_libraries(test_bond_eval_novec PRIVATE crystal_bond GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_bond_eval_novec TEST_PREFIX novec.)

# the volumetric term's sites across bond changes (issue 8: re-forming with the term)
add_executable(test_volumetric_reform test_volumetric_reform.cpp)
target_link_libraries(test_volumetric_reform PRIVATE crystal_bond GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_volumetric_reform)

# the slip step with the one-grain test made once per bond (crystal_bond/slip_pending.hpp, issue 8
# "Speed"): bondSlipStep bit for bit
add_executable(test_slip_pending test_slip_pending.cpp)
target_link_libraries(test_slip_pending PRIVATE crystal_bond GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_slip_pending)

# the cheaper slip step (issue 8 "Speed"): the fast paths against the Lawson-Hanson reference and
# against main's code before the change (tests/bench/slip_main_ref.hpp), and its micro-benchmark
# (figures, not a test: build/tests/core/bench_slip_core, docs/performance.md)
add_executable(test_slip_fast test_slip_fast.cpp)
target_link_libraries(test_slip_fast PRIVATE crystal_bond GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_slip_fast)
add_executable(bench_slip_core ${CMAKE_SOURCE_DIR}/tests/bench/bench_slip_core.cpp)
target_link_libraries(bench_slip_core PRIVATE crystal_bond)

# the leaner one-grain slip arithmetic (issue 8 "Speed", helper sfast): the one-grain step bit for
# bit main's at 86553cc (tests/bench/slip_head_ref.hpp, a frozen copy), cold and warm-started
add_executable(test_slip_lean test_slip_lean.cpp)
target_link_libraries(test_slip_lean PRIVATE crystal_bond GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_slip_lean)
