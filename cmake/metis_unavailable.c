/* Stand-ins for the two METIS functions CHOLMOD refers to, in the fully static eocal command
 * when the system has no static METIS (Debian ships only libmetis.so; cmake/static_deps_link.sh).
 * CHOLMOD calls them only for its METIS nested-dissection ordering of a sparse factorization;
 * eocal's solves are dense (ceres::DENSE_QR), so they are never called. Should one ever be, it
 * returns METIS_ERROR (-4), which CHOLMOD reports as a failed ordering instead of crashing. */
int METIS_NodeND(void) { return -4; }
int METIS_ComputeVertexSeparator(void) { return -4; }
