- - demo_losses
  - pretrain: 0.0528439025208354
    dagger_1: 0.06587983682751655
    dagger_2: 0.06650920685380697
    dagger_3: 0.07102655958384275
    dagger_4: 0.07781130112707615
    dagger_5: 0.08012826710939408
    dagger_6: 0.08458205312490463
    dagger_7: 0.08775457710027695
    dagger_8: 0.08903235755860806
- - demonstration_episodes
  - 480
- - kept
  - dagger_1
- - validation
  - pretrain:
      return: 10499.400106243056
      fairness_ue: 0.8298337842956096
    dagger_1:
      return: 10755.70043429406
      fairness_ue: 0.8227244031315915
    dagger_2:
      return: 10751.19436254788
      fairness_ue: 0.8306523881328387
    dagger_3:
      return: 10396.388677666431
      fairness_ue: 0.8357163448441
    dagger_4:
      return: 10603.965671564296
      fairness_ue: 0.8216408911608154
    dagger_5:
      return: 10274.248688629294
      fairness_ue: 0.8334217998592454
    dagger_6:
      return: 10392.45093247666
      fairness_ue: 0.833483028092701
    dagger_7:
      return: 10752.888152230931
      fairness_ue: 0.8457704918654343
    dagger_8:
      return: 10156.53475758884
      fairness_ue: 0.8625478766161037
