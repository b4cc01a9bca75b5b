/* The README's C example, built against the installed package. */
#include <math.h>
#include <stdio.h>
#include <skewmag/skewmag.h>

int main(void) {
  if (skewmag_version() != SKEWMAG_VERSION_NUMBER) return 1;
  skewmag_fusion_config cfg;
  skewmag_fusion_config_default(&cfg); /* three sensors, Table I mounting, λ = 50 */
  skewmag_fusion *fusion = NULL;
  skewmag_status st = skewmag_fusion_create(&cfg, &fusion);
  if (st != SKEWMAG_OK) {
    fprintf(stderr, "create: %s\n", skewmag_strerror(st));
    return 1;
  }
  skewmag_sample_set s = {.struct_size = sizeof s, .sensor_count = 3, .t = 0.0};
  const double platform[3] = {21.0, 0.0, 43.0}; /* level, facing magnetic north */
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) /* what sensor k reads: R_kᵀ · B */
      s.field_ut[k][a] = cfg.mounting[k][a] * platform[0] + cfg.mounting[k][3 + a] * platform[1] +
                         cfg.mounting[k][6 + a] * platform[2];
  skewmag_output out = {.struct_size = sizeof out};
  st = skewmag_fusion_update(fusion, &s, &out);
  printf("heading %.2f deg (%s)\n", out.heading_deg, skewmag_strerror(st));
  skewmag_fusion_destroy(fusion);
  return st == SKEWMAG_OK && fabs(out.heading_deg) < 1e-6 ? 0 : 1;
}
