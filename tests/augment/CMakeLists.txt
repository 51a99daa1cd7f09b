tdaher_add_test(augment_test
  SOURCES transform_test.cc augmenter_test.cc participation_test.cc mirror_physics_test.cc
  LIBS tdaher::augment tdaher::actor)
