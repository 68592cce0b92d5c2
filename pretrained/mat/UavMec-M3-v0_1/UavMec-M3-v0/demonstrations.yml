- - demo_losses
  - dagger_1: 0.01725924308411777
    dagger_10: 0.018949931487441063
    dagger_11: 0.016883470816537738
    dagger_12: 0.016642313739284872
    dagger_13: 0.01693673518486321
    dagger_14: 0.015639250157400964
    dagger_15: 0.016665806779637932
    dagger_2: 0.022020717822015284
    dagger_3: 0.03711951652541757
    dagger_4: 0.034732024781405926
    dagger_5: 0.023981673941016197
    dagger_6: 0.0217558678612113
    dagger_7: 0.021055558882653713
    dagger_8: 0.019888827009126545
    dagger_9: 0.019480232996866107
    pretrain: 0.01127759930677712
- - demonstration_episodes
  - 680
- - kept
  - dagger_13
- - validation
  - dagger_1:
      fairness_ue: 0.8190588235294117
      return: 10021.107689077082
    dagger_10:
      fairness_ue: 0.8864241745942921
      return: 11566.528566592751
    dagger_11:
      fairness_ue: 0.9107193515704154
      return: 12342.664683047818
    dagger_12:
      fairness_ue: 0.9106520031421839
      return: 11969.288414822091
    dagger_13:
      fairness_ue: 0.9311459650898052
      return: 12412.536306417831
    dagger_14:
      fairness_ue: 0.9147885540643201
      return: 12055.850276470952
    dagger_15:
      fairness_ue: 0.9320891364902507
      return: 12352.271367840962
    dagger_2:
      fairness_ue: 0.8220324963072378
      return: 10580.789556303662
    dagger_3:
      fairness_ue: 0.8954086538461539
      return: 10966.485452642264
    dagger_4:
      fairness_ue: 0.8814051522248244
      return: 11256.42143271365
    dagger_5:
      fairness_ue: 0.881183574879227
      return: 11235.959448622874
    dagger_6:
      fairness_ue: 0.8897060395510422
      return: 11935.76881869713
    dagger_7:
      fairness_ue: 0.9274169346195069
      return: 12047.103467365203
    dagger_8:
      fairness_ue: 0.9064240766073871
      return: 11781.797471064772
    dagger_9:
      fairness_ue: 0.9165442764578834
      return: 11823.80861366214
    pretrain:
      fairness_ue: 0.6203253685815964
      return: 7668.081284995769
