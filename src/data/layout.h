/* layout.h: the names of the files and folders of a dataset on disk (docs/dataset-format.md,
 * docs/prep-pipeline.md). Every stage that reads or writes a dataset takes its names from here,
 * so that the writer and its readers cannot disagree:
 *
 *     DATASET/
 *         views.txt         DATASET_INDEX: the index (data/dataset.h), written last by capture/import
 *         scene.scene       DATASET_SCENE: byte copy of the scanned scene (absent for some imports)
 *         dense/NNNN.exr    the views; each file is named by its line in views.txt
 *         adaptive/         PREP_DIR: what `ldir prep` writes, swapped in whole (prep/prep.h)
 *             patches.bin   STORE_FILE: the patch store (data/store.h)
 *             lookup.bin    PREP_LOOKUP: the patch lookup table (data/lookup_table.h)
 *             report.json   PREP_REPORT: prep's counts and times (prep/prep.h prep_report)
 *             source.txt    PREP_SOURCE: what adaptive/ was made from (the dataset's
 *                           fingerprint, each view's set and CRC-32) and each file's CRC-32
 *                           (data/prep_source.h); the renderer refuses an adaptive/ made from
 *                           other views or holding other files
 *
 * The names carry the prefix of the stage that writes the file; the files' formats are in the
 * headers named beside them.
 */
#ifndef LDIR_DATA_LAYOUT_H
#define LDIR_DATA_LAYOUT_H

#define DATASET_INDEX "views.txt"
#define DATASET_SCENE "scene.scene"

#define PREP_DIR "adaptive"
#define STORE_FILE "patches.bin"
#define PREP_LOOKUP "lookup.bin"
#define PREP_REPORT "report.json"
#define PREP_SOURCE "source.txt"
#define PREP_SOURCE_MAGIC "ldir-source"

#endif
