-- The landmark table as a GIS layer (QGIS, ogr2ogr, ogrinfo): one row per landmark with
-- human columns and a 2-D point, since the raw table holds packed tile ids, descriptor bytes
-- and a PointZ that desktop GIS draws poorly. A plain view: nothing is copied, and it always
-- shows the store as it is. Opened read-only with e.g.
--   ogrinfo -ro -so "PG:$(navmark db url)" landmarks_gis
CREATE VIEW landmarks_gis AS
SELECT l.id,
       l.source_id,
       s.path AS source_path,
       s.acquisition_date,
       k.name AS kind,
       ST_Z(l.position) AS height_m,
       l.sigma_h_m,
       l.sigma_v_m,
       l.abs_scale_m,
       l.orientation_deg,
       l.response,
       l.navrank,
       coalesce(st.queried, 0) AS queried,
       coalesce(st.inliers, 0) AS inliers,
       coalesce(st.outliers, 0) AS outliers,
       l.base_tile,
       ST_Force2D(l.position)::geometry(Point, 4326) AS geom
FROM landmarks l
JOIN reference_sources s ON s.id = l.source_id
JOIN descriptor_kinds k ON k.id = l.descriptor_kind
LEFT JOIN landmark_stats st ON st.landmark_id = l.id;
