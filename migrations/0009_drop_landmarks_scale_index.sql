-- The index on abs_scale_m alone serves no query: a tile's k best are read through the
-- tile-rank index and their scale window is checked on the rows visited; boxes and polygons go
-- through the GiST index. The planner used it only to AND a scan of the whole column into a
-- tile query, which LandmarkStore prevents (custom plans). Its cost was real: a fourth scan of
-- the heap in every first-load build (about a fifth of a 1 M-landmark load, bench_store_queries
-- --compare-partitions), a btree insert per landmark afterwards, and about 22 bytes a landmark.
DROP INDEX landmarks_scale_idx;
