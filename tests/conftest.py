from warp_csph.logging_setup import quiet_warp

quiet_warp()
