import json,glob,sys
O=sys.argv[1]; t=sys.argv[2]
def agg(pattern,method='part-knn'):
    tot={}; n=0; per=[]
    for f in sorted(glob.glob(pattern)):
        if ('nocont' in f) != ('nocont' in pattern): continue
        r=[x for x in json.load(open(f)) if x['method']==method][0]
        k=r['n_test']; n+=k
        for key in ['mean_geodesic_deg','mean_deg','mpjpe_mm','frac_over_15deg','nearest_training_part_pose_deg']:
            tot[key]=tot.get(key,0)+k*r[key]
        per.append((f.split('/')[-1],k,r['mean_geodesic_deg'],r['mpjpe_mm'],r.get('mean_joint_geodesic_deg'),r.get('mean_joint_direction_deg'),r.get('mean_joint_twist_deg')))
    return {k:v/n for k,v in tot.items()},n,per
for label,pat,methods in [('held-out',f'{O}/h{t}_*.json',['part-knn','image-knn','oos']),('held-out nocont',f'{O}/h{t}_*_nocont.json',['part-knn']),('train',f'{O}/t{t}_*.json',['part-knn','image-knn','oos'])]:
    for m in methods:
        a,n,per=agg(pat,m)
        print(label,m,n,' '.join('%s %.3f'%(k,v*(100 if k=='frac_over_15deg' else 1)) for k,v in a.items()))
        if m=='part-knn' and label!='train':
            for p in per: print('   ',p[0],p[1],'geo %.2f mpjpe %.1f'%(p[2],p[3]),'joints',[round(x,1) for x in (p[4] or [])],'dir',[round(x,1) for x in (p[5] or [])],'tw',[round(x,1) for x in (p[6] or [])])
