- - demo_losses
  - pretrain: 0.0010270834754919633
    dagger_1: 0.0014571035973494873
    dagger_2: 0.0012761022709310054
    dagger_3: 0.0009003288549138233
    dagger_4: 0.0006909276818623766
    dagger_5: 0.0005412070560851135
    dagger_6: 0.0005394202610477805
    dagger_7: 0.0003364821612194646
    dagger_8: 0.00031158783996943385
- - demonstration_episodes
  - 400
- - kept
  - dagger_7
- - validation
  - pretrain:
      return: 21431.186207807055
      fairness_ue: 0.941431334622824
    dagger_1:
      return: 21517.512497638432
      fairness_ue: 0.9397505995203836
    dagger_2:
      return: 21243.89909410035
      fairness_ue: 0.9387078109932497
    dagger_3:
      return: 21132.53111006797
      fairness_ue: 0.9385832120329937
    dagger_4:
      return: 21465.8734177974
      fairness_ue: 0.9336872105450659
    dagger_5:
      return: 21699.353966128692
      fairness_ue: 0.9394301317820254
    dagger_6:
      return: 21475.422281368283
      fairness_ue: 0.9381757242039741
    dagger_7:
      return: 21728.411570307413
      fairness_ue: 0.9391859914813062
    dagger_8:
      return: 21671.297861016825
      fairness_ue: 0.9385387261297592
