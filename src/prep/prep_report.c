/* prep_report.c: the report of a prep run as JSON (prep.h, prep_report_json). */
#include "prep/prep_int.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

char *prep_report_json(const prep_report *r)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    if (!f) return NULL;
    const double dense = (double)r->bytes_dense, sparse = (double)r->bytes_sparse;
    fprintf(f, "{\n  \"views\": %d,\n  \"circles\": %d,\n  \"threads\": %d,\n", r->views,
            r->circles, r->threads);
    fprintf(f, "  \"cache\": {\"views\": %ld, \"bytes\": %lld, \"hits\": %ld},\n  \"counts\": {\n",
            r->cache_views, (long long)r->cache_bytes, r->cache_hits);
    fprintf(f, "    \"view_loads\": %ld,\n", r->view_loads);
    fprintf(f, "    \"dense_pixels\": %ld,\n    \"patches\": %ld,\n    \"rects\": %ld,\n"
               "    \"merge_dropped\": %ld,\n    \"merge_whole\": %ld,\n    \"merge_split\": %ld,\n"
               "    \"kept_rects\": %ld,\n    \"redundant_pixels\": %ld,\n    \"kept_pixels\": %ld,\n"
               "    \"bands\": %ld,\n    \"edges\": %ld,\n    \"skipped_edges\": %ld,\n"
               "    \"sample_views\": %ld,\n    \"cut_chosen\": %ld,\n    \"cut_moved\": %ld,\n"
               "    \"cut_found\": %ld,\n    \"cut_unsampled\": %ld,\n    \"thesis_patches\": %ld,\n"
               "    \"thesis_pixels\": %ld,\n    \"coverage_patches\": %ld,\n"
               "    \"coverage_pixels\": %ld,\n    \"final_patches\": %ld,\n    \"final_pixels\": %ld,\n"
               "    \"dense_voxels\": %ld,\n    \"lookup_bands\": %ld,\n    \"lookup_omni\": %ld,\n"
               "    \"lookup_mean_list\": %.3f\n  },\n",
            r->dense_pixels, r->patches, r->rects, r->merge_dropped, r->merge_whole, r->merge_split,
            r->kept_rects, r->px_redundant, r->px_kept, r->bands, r->edges, r->skipped_edges,
            r->sample_views, r->sel_chosen, r->sel_moved, r->sel_found, r->sel_unsampled,
            r->thesis_patches, r->thesis_pixels, r->coverage_patches, r->coverage_pixels,
            r->final_patches, r->final_pixels, r->dense_voxels, r->lookup_bands, r->lookup_omni,
            r->lookup_mean_list);
    fprintf(f, "  \"bytes\": {\n    \"store\": %lld,\n    \"lookup\": %lld,\n    \"dense\": %lld,\n"
               "    \"sparse\": %lld,\n    \"store_over_dense\": %.6f,\n    \"store_over_sparse\": %.6f,\n"
               "    \"adaptive_over_dense\": %.6f\n  },\n",
            (long long)r->bytes_store, (long long)r->bytes_lookup, (long long)r->bytes_dense,
            (long long)r->bytes_sparse, dense > 0 ? r->bytes_store / dense : 0.0,
            sparse > 0 ? r->bytes_store / sparse : 0.0,
            dense > 0 ? (r->bytes_store + r->bytes_lookup) / dense : 0.0);
    fprintf(f, "  \"voxel_m\": %.9g,\n  \"completeness_thesis\": %.6f,\n  \"completeness\": %.6f,\n"
               "  \"walk\": [%.9g, %.9g],\n  \"seconds\": {\n",
            r->voxel, r->completeness_thesis, r->completeness, r->walk_inner, r->walk_outer);
#define PREP_STAGE_JSON(name) fprintf(f, "    \"%s\": %.4f,\n", #name, r->t_##name);
    PREP_STAGES(PREP_STAGE_JSON)
#undef PREP_STAGE_JSON
    fprintf(f, "    \"total\": %.4f\n  }\n}\n", r->t_total);
    if (fclose(f) != 0) {
        free(buf);
        return NULL;
    }
    return buf;
}
