# Bag-of-SIFT preprocessing for train_vision (--params); stored in the model file, so run time
# always uses what the model was trained with. Checked by vision/descriptor.py.
image_scale: 0.4        # 640x480 -> 256x192 before SIFT: >= 30 likelihoods/s on one core (0.5: ~37/s)
max_keypoints: 200      # SIFT keeps the strongest (describing them is half the time)
vocabulary_size: 200    # k-means visual words
min_keypoints: 5        # fewer: no vision evidence this frame (NaN in Belief), not a class
expected_width: 640     # images of another size give no evidence (0 = accept any size)
expected_height: 480
