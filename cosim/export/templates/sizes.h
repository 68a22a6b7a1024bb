/* The model's sizes and the CasADi work-array sizes, shared by the FMI 2 CS and FMI 3 wrappers
 * (cosim/export/templates/fmi2_cs.c, fmi3.c), inserted at their SIZES placeholder (NV and VR_STEP,
 * the value-reference layout, are each wrapper's own). */
#define NX ${NX}
#define NU ${NU}
#define NP ${NP}
#define NY ${NY}
#define NW ${NW}            /* noise channels: the last NW of the NU inputs, driven from SAMPLES */
#define NU_FREE (NU - NW)   /* inputs an importer sets */
#define N_ROWS ${N_ROWS}
#define SAMPLE_PERIOD ${SAMPLE_PERIOD}
#define SAMPLE_T0 ${SAMPLE_T0}
#define SZ_ARG ${SZ_ARG}
#define SZ_RES ${SZ_RES}
#define SZ_IW ${SZ_IW}
#define SZ_W ${SZ_W}
#define DIM(n) ((n) > 0 ? (n) : 1)
