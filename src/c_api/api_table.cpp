// skewmag_get_api: the one entry point a dlopen host needs. The table is
// append-only; see skewmag.h.
#include "skewmag/skewmag.h"

extern "C" {

static const skewmag_api kApiV1 = {
    sizeof(skewmag_api),
    1u,
    skewmag_version,
    skewmag_version_string,
    skewmag_strerror,
    skewmag_status_name,
    skewmag_mounting_preset_rotations,
    skewmag_rotation_from_euler,
    skewmag_rotation_check,
    skewmag_fusion_config_default,
    skewmag_fusion_config_check,
    skewmag_calibration_default,
    skewmag_fusion_size,
    skewmag_fusion_init,
    skewmag_fusion_create,
    skewmag_fusion_destroy,
    skewmag_fusion_reset,
    skewmag_fusion_set_calibration,
    skewmag_fusion_get_config,
    skewmag_fusion_update,
    skewmag_fusion_update_batch,
    skewmag_fusion_last_output,
};

const skewmag_api* skewmag_get_api(uint32_t version) {
  return version >= 1u && version <= SKEWMAG_API_VERSION ? &kApiV1 : nullptr;
}

}  // extern "C"
