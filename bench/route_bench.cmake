# strata-route: costmap, Dijkstra, A*, smoothing and the whole route on a 100 m x 100 m grid at
# 0.05 m (2000 x 2000 cells), and on a bundled map (STRATA_ROUTE_BUNDLE).
strata_bench(route_bench SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/route_bench.cc DEPS strata_route)
